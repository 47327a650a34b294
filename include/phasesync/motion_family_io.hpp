// Moved to phasesync/io/motion_family.hpp (the file loaders live in phasesync/io/). This forwarding
// header keeps the old include path building for one release; include the new path. It has no
// #warning, which would break -Werror builds: docs/architecture.md ("Moved headers") lists every
// move.
#pragma once

#include "phasesync/io/motion_family.hpp"
