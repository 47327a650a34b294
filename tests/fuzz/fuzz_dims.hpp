// A small architecture for the reconstructor harness: the loading code is the same template, but
// a complete file is ~3 KB instead of the shipped 109 KB, so libFuzzer reaches the per-tensor
// checks at ~50x the execution rate (the shipped files are seeds too, for the default Dims).
#pragma once

struct FuzzReconstructorDims {
  static constexpr int channels = 18;
  static constexpr int window = 4;
  static constexpr int kernel = 2;
  static constexpr int conv_channels = 2;
  static constexpr int model = 4;
  static constexpr int heads = 2;
  static constexpr int feedforward = 4;
  static constexpr int layers = 1;
  static constexpr int joints = 3;
  static constexpr double layer_norm_eps = 1e-5;
};
