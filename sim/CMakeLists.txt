# Simulated robots, operators and cameras with ground truth.
vsfix_add_module(sim PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::servo)
