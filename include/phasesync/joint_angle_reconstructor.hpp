// Moved: the reconstructor's computation is now phasesync/joint_angle_reconstructor_view.hpp
// (JointAngleReconstructorView, for bind()), and JointAngleReconstructor with load() is
// phasesync/io/joint_angle_reconstructor.hpp (the file loaders live in phasesync/io/). This
// forwarding header keeps the old include path building for one release (it gives the loading
// class, as before); include the new path. It has no #warning, which would break -Werror builds:
// docs/architecture.md ("Moved headers") lists every move.
#pragma once

#include "phasesync/io/joint_angle_reconstructor.hpp"
