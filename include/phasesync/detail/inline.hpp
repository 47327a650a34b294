// PHASESYNC_ALWAYS_INLINE: for the few small functions of the control step that run many times per
// step (the estimator's candidate cost, 29 a step; the quaternion nlerp, 24 a step; the frame-pair
// split). GCC left them out of line at -O3, and the calls with their argument reloads were a
// fifth of the step's instructions (issue 17, callgrind). Inlining changes no arithmetic.
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define PHASESYNC_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define PHASESYNC_ALWAYS_INLINE inline
#endif
