// PHASESYNC_ALWAYS_INLINE: for the few small functions of the control step that run many times per
// step (the frame-pair splits, 29 a step in the estimator; the row maps of the frame query). GCC
// left such helpers out of line at -O3, and the calls with their argument reloads were a fifth of
// the step's instructions (callgrind; bench/README.md). Inlining changes no arithmetic.
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define PHASESYNC_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define PHASESYNC_ALWAYS_INLINE inline
#endif
