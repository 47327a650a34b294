// Catch2 main of the simulator tests: the project's strict main (tests/support/catch_main.hpp).
#include "support/catch_main.hpp"
