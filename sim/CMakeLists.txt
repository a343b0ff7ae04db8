file(GLOB CEMRRL_SIM_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(cemrrl_sim ${CEMRRL_SIM_SRCS})
target_include_directories(cemrrl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_sim PUBLIC cemrrl_base Eigen3::Eigen)


file(GLOB CEMRRL_SIM_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
foreach(src ${CEMRRL_SIM_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_bench(${name} ${src} LIBS cemrrl_sim)
endforeach()
