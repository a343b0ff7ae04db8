# Every *_test.cc here is one test program linked against cemrrl_planner.
file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${tests})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_test(planner_${name} ${src} LIBS cemrrl_planner)
endforeach()
