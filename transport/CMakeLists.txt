# Graph edges carried between processes over Eclipse Cyclone DDS (DESIGN.md section 1:
# transport -> core). The wire types are generated from idl/vsfix_msgs.idl by Cyclone's idlc (C):
# they and dds.h stay in src/, the public headers show our own types only.
enable_language(C)
idlc_generate(TARGET vsfix_msgs_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/vsfix_msgs.idl
              DEFAULT_EXTENSIBILITY final)
vsfix_add_module(transport
  SOURCES src/dds.cpp
  PUBLIC_DEPS vsfix::core
  PRIVATE_DEPS vsfix_msgs_idl vsfix::thirdparty::dds)
