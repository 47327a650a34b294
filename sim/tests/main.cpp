// Catch2 main of the simulator tests.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
