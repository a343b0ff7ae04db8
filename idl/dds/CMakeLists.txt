# cemrrl_idl: DDS topic types (idlc, C), RAII participant/topic/reader/writer, QoS
# profiles, conversion to plain C++ messages (src/convert.cc only) and validation.
idlc_generate(TARGET cemrrl_dds_types FILES ${CMAKE_CURRENT_SOURCE_DIR}/cemrrl_topics.idl)

# The default Cyclone configuration (deploy/cyclonedds/loopback.xml) is compiled in, so a
# process uses loopback-only DDS even when started outside the source tree.
get_filename_component(CEMRRL_LOOPBACK_XML
  ${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/cyclonedds/loopback.xml ABSOLUTE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CEMRRL_LOOPBACK_XML})
file(READ ${CEMRRL_LOOPBACK_XML} CEMRRL_LOOPBACK_XML_TEXT)
# Inline XML goes to dds_create_domain: drop the prolog, keep the element tree.
string(REGEX REPLACE "<\\?xml[^>]*>" "" CEMRRL_LOOPBACK_XML_TEXT "${CEMRRL_LOOPBACK_XML_TEXT}")
configure_file(src/loopback_xml.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/loopback_xml.h @ONLY)

# DDS Security plugins: Debian ships them beside libddsc in a private folder that is not on
# the loader path, so their absolute folder is found here and compiled in
# ($CEMRRL_DDS_SECURITY_LIBDIR overrides it at run time).
find_package(OpenSSL REQUIRED)
get_target_property(_ddsc_lib CycloneDDS::ddsc LOCATION)
get_filename_component(_ddsc_dir "${_ddsc_lib}" DIRECTORY)
find_path(CEMRRL_DDS_SECURITY_LIBDIR libdds_security_auth.so
  HINTS ${_ddsc_dir}/libddsc0debian ${_ddsc_dir}
        /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian
  NO_DEFAULT_PATH)
if(NOT CEMRRL_DDS_SECURITY_LIBDIR)
  message(WARNING "Cyclone DDS Security plugins (libdds_security_auth.so) not found: "
                  "--security will fail until CEMRRL_DDS_SECURITY_LIBDIR names their folder")
  set(CEMRRL_DDS_SECURITY_LIBDIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian")
endif()

add_library(cemrrl_idl
  src/convert.cc
  src/entity.cc
  src/participant.cc
  src/qos.cc
  src/validate.cc
  src/endpoints.cc
  src/security.cc
  src/run_guard.cc)
target_include_directories(cemrrl_idl
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(cemrrl_idl
  PUBLIC cemrrl_base
  PRIVATE cemrrl_dds_types CycloneDDS::ddsc cemrrl_logging OpenSSL::Crypto)
target_compile_definitions(cemrrl_idl PRIVATE
  CEMRRL_LOOPBACK_XML_PATH="${CEMRRL_LOOPBACK_XML}"
  CEMRRL_DDS_SECURITY_LIBDIR="${CEMRRL_DDS_SECURITY_LIBDIR}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/transport_bench.cc)
  cemrrl_add_bench(transport_bench bench/transport_bench.cc LIBS cemrrl_idl CLI11::CLI11 Threads::Threads)
endif()
