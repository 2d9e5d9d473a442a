# tests of the transport module (DDS on the loopback interface, within one process)
vsfix_add_test(transport_dds_test SOURCES dds_test.cpp LIBS vsfix::transport LABEL integration)
vsfix_add_test(transport_nodes_test SOURCES nodes_test.cpp LIBS vsfix::transport LABEL integration)
