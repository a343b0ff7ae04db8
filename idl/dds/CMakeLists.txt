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

add_library(cemrrl_idl
  src/convert.cc
  src/entity.cc
  src/participant.cc
  src/qos.cc
  src/validate.cc
  src/endpoints.cc)
target_include_directories(cemrrl_idl
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(cemrrl_idl
  PUBLIC cemrrl_base
  PRIVATE cemrrl_dds_types CycloneDDS::ddsc cemrrl_logging)
target_compile_definitions(cemrrl_idl PRIVATE
  CEMRRL_LOOPBACK_XML_PATH="${CEMRRL_LOOPBACK_XML}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/transport_bench.cc)
  cemrrl_add_bench(transport_bench bench/transport_bench.cc LIBS cemrrl_idl CLI11::CLI11 Threads::Threads)
endif()
