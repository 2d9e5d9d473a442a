# tests of the core module
vsfix_add_test(core_transform_test SOURCES transform_test.cpp LIBS vsfix::core LABEL unit)
vsfix_add_test(core_graph_test SOURCES graph_test.cpp LIBS vsfix::core LABEL unit)
vsfix_add_test(core_config_test SOURCES config_test.cpp LIBS vsfix::core LABEL unit)
vsfix_add_test(core_schema_test SOURCES schema_test.cpp LIBS vsfix::core LABEL unit)
vsfix_add_test(core_report_test SOURCES report_test.cpp
               LIBS vsfix::core nlohmann_json::nlohmann_json LABEL unit)
vsfix_add_test(core_clock_test SOURCES clock_test.cpp LIBS vsfix::core LABEL unit)
vsfix_add_test(core_live_test SOURCES live_test.cpp LIBS vsfix::core LABEL integration)
