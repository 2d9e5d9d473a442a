vsfix_add_test(sim_micron_test SOURCES micron_test.cpp LIBS vsfix::sim LABEL unit)
