// Moved to phasesync/io/source_gait.hpp (the file loaders live in phasesync/io/). This forwarding
// header keeps the old include path building for one release; include the new path. It has no
// #warning, which would break -Werror builds: docs/architecture.md ("Moved headers") lists every
// move.
#pragma once

#include "phasesync/io/source_gait.hpp"
