# cemrrl_policy: the deployable inference library (exported team policies). Depends on Eigen
# only, so a robot's software can link it without DDS, protobuf or any training code;
# installed with a CMake package: find_package(cemrrl) then link cemrrl::policy.
add_library(cemrrl_policy src/team_policy.cc)
add_library(cemrrl::policy ALIAS cemrrl_policy)
target_include_directories(cemrrl_policy PUBLIC
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(cemrrl_policy PRIVATE Eigen3::Eigen $<BUILD_INTERFACE:cemrrl_base>)  # base/hash.h, header-only
target_compile_features(cemrrl_policy PUBLIC cxx_std_20)
set_target_properties(cemrrl_policy PROPERTIES EXPORT_NAME policy)

# cemrrl_policy_sim: a team file played in our simulator as its training world ran it (the
# tracker and the residual controller around the file's actors); for evaluation and the
# example below, never for a robot.
add_library(cemrrl_policy_sim sim/src/team_in_simulator.cc)
target_include_directories(cemrrl_policy_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(cemrrl_policy_sim PUBLIC cemrrl_policy cemrrl_sim)

# An example a robotics user can start from: drives a simulated team with an exported file.
add_executable(cemrrl-drive-team example/drive_team.cc)
target_link_libraries(cemrrl-drive-team PRIVATE cemrrl_policy_sim)
set_target_properties(cemrrl-drive-team PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS cemrrl_policy EXPORT cemrrlTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/cemrrl/policy DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cemrrl)
install(EXPORT cemrrlTargets NAMESPACE cemrrl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cemrrl)
configure_package_config_file(cemrrlConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/cemrrlConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cemrrl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cemrrlConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cemrrlConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/cemrrlConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cemrrl)
