// phasesync-flash-header: writes the data a firmware needs as one C++ header of `const` arrays
// (flash on a microcontroller), from the same files the desktop loaders read:
//   - a motion bank built from the source gait CSV (all 17 paper variants, or a chosen subset),
//   - a recurrent actor (safetensors, rsl_rl layout; recurrent_actor.hpp),
//   - a joint-angle reconstructor (safetensors; joint_angle_reconstructor.hpp).
// Each is loaded through the library's own loader (so every check of the loader applies) and
// written exactly: hexadecimal floating-point literals, bit for bit, in <out>_data.cpp (compile it
// once, into the program); <out>.hpp declares the arrays and binds them with
// phasesync/flash_data.hpp:
//   NS::bank()                  -> MotionBankView<S>
//   NS::actor()                 -> RecurrentActorView<S>   (bind a FixedRecurrentActor to it)
//   NS::reconstructor_weights() -> const ReconstructorWeights<S>&  (bind a
//   JointAngleReconstructorView)
// The output file is written to a temporary name and renamed, so it is complete or absent.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "phasesync/flash_data.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/io/motion_family.hpp"
#include "phasesync/io/recurrent_actor.hpp"

namespace {

struct Options {
  std::string scalar = "float";
  std::string gait_csv;
  std::string variants = "all";
  std::string policy;
  std::string reconstructor;
  std::string name_space = "phasesync_flash";
  std::string out;
};

template <typename S>
const char* scalar_name() {
  return sizeof(S) == 4 ? "float" : "double";
}

// One exact literal: hex float, with the f suffix for float.
template <typename S>
void put_scalar(std::ostringstream& o, S v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, sizeof(S) == 4 ? "%af" : "%a", static_cast<double>(v));
  o << buf;
}

// The header declares each array; the data file defines it (one translation unit compiles the
// values, however many include the header).
struct Output {
  std::ostringstream header;
  std::ostringstream data;
};

// Zeroed scalars aligned for the type T placed in them: a std::vector<S> is only aligned for S
// (16 bytes from malloc), and Eigen's fixed-size members of MotionFrame and the weights need 32 or
// 64 with AVX or AVX-512 (a -march=native build crashed on an aligned store).
template <typename S>
using AlignedScalars = std::vector<S, Eigen::aligned_allocator<S>>;

template <typename S, typename T>
AlignedScalars<S> zeroed_image(std::size_t n) {
  static_assert(
      alignof(T) <= (EIGEN_MAX_ALIGN_BYTES > 16 ? EIGEN_MAX_ALIGN_BYTES : 16),
      "Eigen::aligned_allocator aligns to EIGEN_MAX_ALIGN_BYTES (malloc's 16 without it)");
  AlignedScalars<S> image(n, S(0));
  if (reinterpret_cast<std::uintptr_t>(image.data()) % alignof(T) != 0) {
    throw std::runtime_error("phasesync-flash-header: image storage is not aligned");
  }
  return image;
}

template <typename S>
void put_array(Output& o, const std::string& name, const S* data, std::size_t n,
               std::size_t align) {
  o.header << "alignas(" << align << ") extern const " << scalar_name<S>() << ' ' << name << '['
           << n << "];\n";
  o.data << "alignas(" << align << ") const " << scalar_name<S>() << ' ' << name << '[' << n
         << "] = {";
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 8 == 0) o.data << "\n    ";
    put_scalar(o.data, data[i]);
    o.data << ',';
  }
  o.data << "\n};\n";
}

std::vector<int> parse_variants(const std::string& spec, int available, std::string* error) {
  std::vector<int> v;
  if (spec == "all") {
    for (int i = 0; i < available; ++i) v.push_back(i);
    return v;
  }
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long k = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || end != item.c_str() + item.size() || k < 0 || k >= available) {
      *error = "--variants: '" + item + "' is not a bank index in [0, " +
               std::to_string(available - 1) + "]";
      return {};
    }
    for (int seen : v) {
      if (seen == int(k)) {
        *error = "--variants: index " + item + " given twice";
        return {};
      }
    }
    v.push_back(int(k));
  }
  if (v.empty()) *error = "--variants: no index given";
  return v;
}

template <typename S>
bool write_bank(Output& out, const Options& opt, std::string* error) {
  using namespace phasesync;
  std::ostringstream& o = out.header;
  auto bank = std::make_unique<PaperMotionBank<S>>();
  if (!load_paper_motion_bank(opt.gait_csv, *bank, error)) return false;
  const std::vector<int> chosen = parse_variants(opt.variants, bank->num_variants(), error);
  if (chosen.empty()) return false;
  const int n = bank->frames_per_cycle();
  const std::size_t stride = kMotionFrameScalars<S>;
  // Zeroed storage, frames copied member by member: the padding of the image stays 0.
  auto image = zeroed_image<S, MotionFrame<S>>(chosen.size() * std::size_t(n) * stride);
  for (std::size_t v = 0; v < chosen.size(); ++v) {
    for (int i = 0; i < n; ++i) {
      void* slot = image.data() + (v * std::size_t(n) + std::size_t(i)) * stride;
      auto* f = new (slot) MotionFrame<S>;
      const MotionFrame<S>& src = bank->frame(chosen[v], i);
      f->joint_position_rad = src.joint_position_rad;
      f->joint_velocity_radps = src.joint_velocity_radps;
      f->torso_orientation = src.torso_orientation;
      for (std::size_t b = 0; b < src.bodies.size(); ++b) f->bodies[b] = src.bodies[b];
    }
  }
  o << "\n// Motion bank: " << chosen.size() << " of " << bank->num_variants() << " variants x "
    << n << " frames, from " << opt.gait_csv << "\n";
  o << "inline constexpr int kBankVariants = " << chosen.size() << ";\n";
  o << "inline constexpr int kBankFramesPerCycle = " << n << ";\n";
  o << "static_assert(sizeof(phasesync::MotionFrame<" << scalar_name<S>()
    << ">) == " << sizeof(MotionFrame<S>) << " && alignof(phasesync::MotionFrame<"
    << scalar_name<S>() << ">) == " << alignof(MotionFrame<S>)
    << ", \"MotionFrame layout differs from the generator's; regenerate with this compiler\");\n";
  put_array(out, "kBankFrameImage", image.data(), image.size(), alignof(MotionFrame<S>));
  o << "inline const phasesync::MotionVariantInfo<" << scalar_name<S>() << "> kBankVariantInfo["
    << chosen.size() << "] = {\n";
  for (int v : chosen) {
    const MotionVariantInfo<S>& info = bank->variant(v);
    o << "    {" << info.id << ", {";
    put_scalar(o, info.scales.hip);
    o << ", ";
    put_scalar(o, info.scales.knee);
    o << ", ";
    put_scalar(o, info.scales.ankle);
    o << "}, ";
    put_scalar(o, info.stride_length_m);
    o << "},\n";
  }
  o << "};\n";
  o << "inline phasesync::MotionBankView<" << scalar_name<S>() << "> bank() noexcept {\n"
    << "  return phasesync::flash_motion_bank(kBankFrameImage, kBankVariantInfo, kBankVariants,\n"
    << "                                      kBankFramesPerCycle, ";
  put_scalar(o, bank->frame_rate_hz());
  o << ");\n}\n";
  return true;
}

template <typename S>
bool write_actor(Output& out, const Options& opt, std::string* error) {
  using namespace phasesync;
  std::ostringstream& o = out.header;
  RecurrentActor<S> actor;
  RecurrentActorLoadOptions lo;
  lo.expected_observation_size = paper::kActorObservationDim;
  if (!actor.load(opt.policy, error, lo)) return false;
  const RecurrentActorView<S> v = actor.view();
  const std::size_t h = std::size_t(v.hidden_size), obs = std::size_t(v.observation_size);
  o << "\n// Recurrent actor from " << opt.policy << ": GRU " << h << " on " << obs << " inputs, "
    << v.num_layers << " Linear layers\n";
  put_array(out, "kActorWeightIh", v.weight_ih, 3 * h * obs, 16);
  put_array(out, "kActorWeightHh", v.weight_hh, 3 * h * h, 16);
  put_array(out, "kActorBiasIh", v.bias_ih, 3 * h, 16);
  put_array(out, "kActorBiasHh", v.bias_hh, 3 * h, 16);
  for (int l = 0; l < v.num_layers; ++l) {
    const std::size_t rows = std::size_t(v.layer_rows[std::size_t(l)]);
    const std::size_t cols = std::size_t(v.layer_cols(l));
    put_array(out, "kActorLayer" + std::to_string(l) + "Weight", v.layer_weight[std::size_t(l)],
              rows * cols, 16);
    put_array(out, "kActorLayer" + std::to_string(l) + "Bias", v.layer_bias[std::size_t(l)], rows,
              16);
  }
  if (v.normalizer_mean != nullptr) {
    put_array(out, "kActorNormalizerMean", v.normalizer_mean, obs, 16);
    put_array(out, "kActorNormalizerDenominator", v.normalizer_denominator, obs, 16);
  }
  o << "inline phasesync::RecurrentActorView<" << scalar_name<S>() << "> actor() noexcept {\n"
    << "  phasesync::RecurrentActorView<" << scalar_name<S>() << "> v;\n"
    << "  v.observation_size = " << obs << ";\n  v.hidden_size = " << h
    << ";\n  v.num_layers = " << v.num_layers << ";\n"
    << "  v.weight_ih = kActorWeightIh;\n  v.weight_hh = kActorWeightHh;\n"
    << "  v.bias_ih = kActorBiasIh;\n  v.bias_hh = kActorBiasHh;\n";
  for (int l = 0; l < v.num_layers; ++l) {
    o << "  v.layer_weight[" << l << "] = kActorLayer" << l << "Weight;\n  v.layer_bias[" << l
      << "] = kActorLayer" << l << "Bias;\n  v.layer_rows[" << l
      << "] = " << v.layer_rows[std::size_t(l)] << ";\n";
  }
  if (v.normalizer_mean != nullptr) {
    o << "  v.normalizer_mean = kActorNormalizerMean;\n"
      << "  v.normalizer_denominator = kActorNormalizerDenominator;\n";
  }
  o << "  v.action_clip = ";
  if (std::isinf(v.action_clip)) {  // "action_clip": "none" (no bound)
    o << "std::numeric_limits<" << scalar_name<S>() << ">::infinity()";
  } else {
    put_scalar(o, v.action_clip);
  }
  o << ";\n  v.activation = phasesync::Activation::"
    << (v.activation == phasesync::Activation::Tanh   ? "Tanh"
        : v.activation == phasesync::Activation::Relu ? "Relu"
                                                      : "Elu")
    << ";\n  return v;\n}\n";
  return true;
}

template <typename S>
bool write_reconstructor(Output& out, const Options& opt, std::string* error) {
  using namespace phasesync;
  using Weights = ReconstructorWeights<S>;
  std::ostringstream& o = out.header;
  JointAngleReconstructor<S> rec;
  if (!rec.load(opt.reconstructor, error)) return false;
  static_assert(sizeof(Weights) % sizeof(S) == 0, "whole scalars");
  auto image = zeroed_image<S, Weights>(sizeof(Weights) / sizeof(S));
  auto* w = new (image.data()) Weights;
  // Member-wise copy through the tensor list keeps the zeroed padding.
  const Weights& src = rec.weights();
  const_cast<Weights&>(src).for_each_tensor(
      [&](const std::string& name, const std::vector<std::int64_t>&, S* data, std::size_t n) {
        w->for_each_tensor(
            [&](const std::string& other, const std::vector<std::int64_t>&, S* dst, std::size_t m) {
              if (other == name && m == n) std::memcpy(dst, data, n * sizeof(S));
            });
      });
  w->layer_norm_eps = src.layer_norm_eps;
  o << "\n// Joint-angle reconstructor from " << opt.reconstructor << "\n";
  o << "static_assert(sizeof(phasesync::ReconstructorWeights<" << scalar_name<S>()
    << ">) == " << sizeof(Weights) << " && alignof(phasesync::ReconstructorWeights<"
    << scalar_name<S>() << ">) == " << alignof(Weights)
    << ", \"ReconstructorWeights layout differs from the generator's; regenerate\");\n";
  put_array(out, "kReconstructorImage", image.data(), image.size(), alignof(Weights));
  o << "inline const phasesync::ReconstructorWeights<" << scalar_name<S>()
    << ">& reconstructor_weights() noexcept {\n"
    << "  return phasesync::flash_weights<phasesync::ReconstructorWeights<" << scalar_name<S>()
    << ">>(kReconstructorImage);\n}\n";
  return true;
}

template <typename S>
bool generate(const Options& opt, const std::string& header_name, std::string& header_text,
              std::string& data_text, std::string* error) {
  Output out;
  std::ostringstream& o = out.header;
  out.data << "// Generated by phasesync-flash-header: the values declared in " << header_name
           << "; do not edit.\n#include \"" << header_name << "\"\n\nnamespace " << opt.name_space
           << " {\n";
  o << "// Generated by phasesync-flash-header (firmware/tools/phasesync_flash_header.cpp); do "
       "not edit.\n// Scalar: "
    << scalar_name<S>() << ". Bind with phasesync/flash_data.hpp.\n#pragma once\n\n"
    << "#include \"phasesync/flash_data.hpp\"\n";
  if (!opt.reconstructor.empty()) {
    o << "#include \"phasesync/joint_angle_reconstructor_view.hpp\"\n";
  }
  o << "\nnamespace " << opt.name_space << " {\n";
  if (!opt.gait_csv.empty() && !write_bank<S>(out, opt, error)) return false;
  if (!opt.policy.empty() && !write_actor<S>(out, opt, error)) return false;
  if (!opt.reconstructor.empty() && !write_reconstructor<S>(out, opt, error)) return false;
  o << "\n}  // namespace " << opt.name_space << "\n";
  out.data << "\n}  // namespace " << opt.name_space << "\n";
  header_text = o.str();
  data_text = out.data.str();
  return true;
}

// Writes to a temporary name and renames: the file is complete or absent.
bool write_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    std::fprintf(stderr, "phasesync-flash-header: %s: cannot write\n", tmp.c_str());
    return false;
  }
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !written || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    std::fprintf(stderr, "phasesync-flash-header: %s: write failed\n", path.c_str());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"Write a motion bank, a policy and a reconstructor as a C++ header of const arrays"};
  app.add_option("--scalar", opt.scalar, "float or double")
      ->type_name("SCALAR")
      ->check(CLI::IsMember({"float", "double"}))
      ->capture_default_str();
  app.add_option("--gait-csv", opt.gait_csv, "Source gait CSV the bank is built from")
      ->type_name("FILE");
  app.add_option("--variants", opt.variants, "'all' or comma-separated bank indices, e.g. 0,3,7")
      ->type_name("VARIANTS")
      ->capture_default_str();
  app.add_option("--policy", opt.policy, "Recurrent actor (.safetensors)")->type_name("FILE");
  app.add_option("--reconstructor", opt.reconstructor, "Joint-angle reconstructor (.safetensors)")
      ->type_name("FILE");
  app.add_option("--namespace", opt.name_space, "C++ namespace of the data")
      ->type_name("NAME")
      ->capture_default_str();
  app.add_option("--out", opt.out,
                 "Header to write (NAME.hpp); the data goes to NAME_data.cpp beside it, to be "
                 "compiled into the firmware")
      ->type_name("FILE.hpp")
      ->required();
  CLI11_PARSE(app, argc, argv);
  if (opt.gait_csv.empty() && opt.policy.empty() && opt.reconstructor.empty()) {
    std::fprintf(stderr,
                 "phasesync-flash-header: nothing to write (give --gait-csv, --policy or "
                 "--reconstructor)\n");
    return 2;
  }
  if (opt.out.size() < 5 || opt.out.substr(opt.out.size() - 4) != ".hpp") {
    std::fprintf(stderr, "phasesync-flash-header: --out must name a .hpp file\n");
    return 2;
  }
  const std::string data_path = opt.out.substr(0, opt.out.size() - 4) + "_data.cpp";
  const std::size_t slash = opt.out.find_last_of('/');
  const std::string header_name = slash == std::string::npos ? opt.out : opt.out.substr(slash + 1);
  std::string header, data, error;
  const bool ok = opt.scalar == "float" ? generate<float>(opt, header_name, header, data, &error)
                                        : generate<double>(opt, header_name, header, data, &error);
  if (!ok) {
    std::fprintf(stderr, "phasesync-flash-header: %s\n", error.c_str());
    return 1;
  }
  // Data first, header last: a build that sees the header sees complete data.
  if (!write_file(data_path, data) || !write_file(opt.out, header)) {
    std::remove(data_path.c_str());
    return 1;
  }
  // Two files from one --out: name both, so the second one is not a surprise.
  std::printf("phasesync-flash-header: wrote %s and %s (compile %s into the firmware)\n",
              opt.out.c_str(), data_path.c_str(), data_path.c_str());
  return 0;
}
