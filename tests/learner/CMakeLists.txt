# Every *_test.cc here is one test program linked against cemrrl_learner.
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${tests})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_test(learner_${name} ${src} LIBS cemrrl_learner)
  target_compile_definitions(learner_${name} PRIVATE CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
endforeach()
