// Neural inference benchmarks (2-core target machines). In one run, so that ratios are
// meaningful on a noisy shared machine:
//   - the fp32 and bf16 GEMM peak through oneDNN (the roofline the networks are judged by);
//   - SuperPoint (official widths) at 752x480 and 376x240, fp32 and bf16: ms, conv GFLOP/s, % of
//     the fp32 (or bf16) peak, plus the steady-state allocations and page faults per frame;
//   - LightGlue at 256/512/1024 keypoints: the official 9-layer 256-d size with random weights,
//     and the real LighterGlue-L3 on XFeat keypoints of consecutive V1_01 frames;
//   - adaptive depth/width against full depth, when weights with confidence heads are given in
//     $SUPERVINS_LIGHTGLUE_WEIGHTS (with $SUPERVINS_SUPERPOINT_WEIGHTS for the matching extractor).
// Random weights cost exactly what trained ones cost; they only make adaptive exits meaningless.
//
//   ./build/bin/bench_nn --benchmark_min_time=2

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <random>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <oneapi/dnnl/dnnl.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/nn/lightglue.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/superpoint.h"
#include "supervins/nn/xfeat.h"

// Counts every operator new of the process, to show that a steady-state frame allocates nothing.
namespace {
std::atomic<long> g_allocations{0};
}
// The replaced operator new takes its memory from malloc, so free() is the matching release;
// GCC cannot see the replacement and warns at every delete.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {

namespace fs = std::filesystem;
using namespace supervins::nn;

/// ../shared next to the source tree, or $SUPERVINS_SHARED.
fs::path sharedDir() {
  const char* env = std::getenv("SUPERVINS_SHARED");
  return env != nullptr ? fs::path(env) : fs::path(SUPERVINS_SHARED_DIR);
}

long minorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

double secondsOf(const std::function<void()>& f, int repeats) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < repeats; ++i) f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats;
}

/// GEMM peak through oneDNN's matmul, 1024^3, best of 5 runs. Measured once per process.
struct Peak {
  double fp32 = 0, bf16 = 0;
};
const Peak& peak() {
  static const Peak p = [] {
    Peak result;
    dnnl::engine engine(dnnl::engine::kind::cpu, 0);
    dnnl::stream stream(engine);
    using dt = dnnl::memory::data_type;
    using tag = dnnl::memory::format_tag;
    const int n = 1024;
    for (const dt type : {dt::f32, dt::bf16}) {
      const dnnl::memory::desc a({n, n}, type, tag::ab), b({n, n}, type, tag::any), c({n, n}, dt::f32, tag::ab);
      const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a, b, c), engine);
      dnnl::matmul mm(pd);
      dnnl::memory ma(a, engine), mb(pd.weights_desc(), engine), mc(c, engine);
      const std::unordered_map<int, dnnl::memory> args{{DNNL_ARG_SRC, ma}, {DNNL_ARG_WEIGHTS, mb}, {DNNL_ARG_DST, mc}};
      double best = 1e9;
      for (int r = 0; r < 5; ++r)
        best = std::min(best, secondsOf(
                                  [&] {
                                    mm.execute(stream, args);
                                    stream.wait();
                                  },
                                  3));
      (type == dt::f32 ? result.fp32 : result.bf16) = 2.0 * n * n * n / best * 1e-9;
    }
    return result;
  }();
  return p;
}

void BM_GemmPeak(benchmark::State& state) {
  const bool bf16 = state.range(0) == 1;
  for (auto _ : state) benchmark::DoNotOptimize(peak());
  state.counters["GFLOP/s"] = bf16 ? peak().bf16 : peak().fp32;
  state.SetLabel(bf16 ? "bf16 matmul 1024^3" : "fp32 matmul 1024^3");
}
BENCHMARK(BM_GemmPeak)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

/// Random weights of the given SuperPoint widths, written once into the temp folder.
fs::path randomSuperPoint() {
  const fs::path path = fs::temp_directory_path() / "supervins_bench_superpoint.safetensors";
  if (fs::exists(path)) return path;
  const char* names[12] = {"conv1a", "conv1b", "conv2a", "conv2b", "conv3a", "conv3b",
                           "conv4a", "conv4b", "convPa", "convPb", "convDa", "convDb"};
  const int in[12] = {1, 64, 64, 64, 64, 128, 128, 128, 128, 256, 128, 256};
  const int out[12] = {64, 64, 64, 64, 128, 128, 128, 128, 256, 65, 256, 256};
  std::mt19937 rng(1);
  std::vector<TensorToWrite> t;
  for (int i = 0; i < 12; ++i) {
    const int k = (i == 9 || i == 11) ? 1 : 3;
    std::normal_distribution<float> dist(0.f, std::sqrt(2.f / static_cast<float>(in[i] * k * k)));
    TensorToWrite w{std::string(names[i]) + ".weight", {out[i], in[i], k, k}, {}, {}};
    for (int j = 0; j < out[i] * in[i] * k * k; ++j) w.f32.push_back(dist(rng));
    t.push_back(w);
    t.push_back(
        {std::string(names[i]) + ".bias", {out[i]}, std::vector<float>(static_cast<std::size_t>(out[i]), 0.01f), {}});
  }
  writeSafetensors(path, t);
  return path;
}

cv::Mat benchImage(int width, int height) {
  const fs::path frame = sharedDir() / "data/real/kimera_micro_euroc_V1_01/mav0/cam0/data/1403715273262142976.png";
  cv::Mat img = cv::imread(frame.string(), cv::IMREAD_GRAYSCALE);
  if (img.empty()) {
    img = cv::Mat(480, 752, CV_8UC1);
    cv::randu(img, 0, 255);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 2.0);
  }
  cv::Mat out;
  cv::resize(img, out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return out;
}

void BM_SuperPoint(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const bool bf16 = state.range(2) == 1;
  SuperPointConfig config;
  config.max_keypoints = 1024;
  config.precision = bf16 ? Precision::kBf16 : Precision::kFp32;
  SuperPoint net(randomSuperPoint(), config);
  const cv::Mat image = benchImage(width, height);
  Features features;
  net.detectAndDescribe(image, features);  // builds the graph and sizes every buffer
  net.detectAndDescribe(image, features);
  const std::size_t buffers = net.bufferAllocations();
  const long allocs0 = g_allocations.load(), faults0 = minorFaults();
  double network_ms = 0, post_ms = 0;
  for (auto _ : state) {
    net.detectAndDescribe(image, features);
    network_ms += net.lastNetworkMs();
    post_ms += net.lastPostprocessMs();
  }
  const double frames = static_cast<double>(state.iterations());
  const double gflop = net.convGflop();
  state.counters["network_ms"] = network_ms / frames;
  state.counters["postprocess_ms"] = post_ms / frames;
  state.counters["conv_GFLOP"] = gflop;
  state.counters["conv_GFLOP/s"] = gflop / (network_ms / frames * 1e-3);
  const double roof = bf16 ? peak().bf16 : peak().fp32;
  state.counters["%_of_peak"] = 100.0 * gflop / (network_ms / frames * 1e-3) / roof;
  state.counters["%_of_fp32_peak"] = 100.0 * gflop / (network_ms / frames * 1e-3) / peak().fp32;
  state.counters["allocs/frame"] = static_cast<double>(g_allocations.load() - allocs0) / frames;
  state.counters["page_faults/frame"] = static_cast<double>(minorFaults() - faults0) / frames;
  state.counters["buffer_reallocs"] = static_cast<double>(net.bufferAllocations() - buffers);
  state.SetLabel(fmt::format("{} {}x{}, {} keypoints", bf16 ? "bf16" : "fp32", width, height, features.size()));
}
BENCHMARK(BM_SuperPoint)
    ->Args({752, 480, 0})
    ->Args({752, 480, 1})
    ->Args({376, 240, 0})
    ->Args({376, 240, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Random LightGlue weights of the official SuperPoint size (9 layers, 256-d, 4 heads).
fs::path randomLightGlue() {
  const fs::path path = fs::temp_directory_path() / "supervins_bench_lightglue.safetensors";
  if (fs::exists(path)) return path;
  const int d = 256;
  std::mt19937 rng(2);
  std::vector<TensorToWrite> t;
  const auto lin = [&](const std::string& name, int out, int in) {
    std::normal_distribution<float> dist(0.f, 1.f / std::sqrt(static_cast<float>(in)));
    TensorToWrite w{name + ".weight", {out, in}, {}, {}};
    for (int j = 0; j < out * in; ++j) w.f32.push_back(dist(rng));
    t.push_back(w);
    t.push_back({name + ".bias", {out}, std::vector<float>(static_cast<std::size_t>(out), 0.f), {}});
  };
  const auto norm = [&](const std::string& name) {
    t.push_back({name + ".weight", {2 * d}, std::vector<float>(2 * d, 1.f), {}});
    t.push_back({name + ".bias", {2 * d}, std::vector<float>(2 * d, 0.f), {}});
  };
  for (int i = 0; i < 9; ++i) {
    const std::string s = fmt::format("transformers.{}.self_attn.", i),
                      c = fmt::format("transformers.{}.cross_attn.", i);
    lin(s + "Wqkv", 3 * d, d);
    lin(s + "out_proj", d, d);
    lin(s + "ffn.0", 2 * d, 2 * d);
    norm(s + "ffn.1");
    lin(s + "ffn.3", d, 2 * d);
    lin(c + "to_qk", d, d);
    lin(c + "to_v", d, d);
    lin(c + "to_out", d, d);
    lin(c + "ffn.0", 2 * d, 2 * d);
    norm(c + "ffn.1");
    lin(c + "ffn.3", d, 2 * d);
    lin(fmt::format("log_assignment.{}.final_proj", i), d, d);
    lin(fmt::format("log_assignment.{}.matchability", i), 1, d);
    if (i < 8) lin(fmt::format("token_confidence.{}.token.0", i), 1, d);
  }
  std::normal_distribution<float> dist(0.f, 1.f);
  TensorToWrite wr{"posenc.Wr.weight", {32, 2}, {}, {}};
  for (int j = 0; j < 64; ++j) wr.f32.push_back(dist(rng));
  t.push_back(wr);
  writeSafetensors(path, t);
  return path;
}

Features randomFeatures(int n, int dim, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0.f, 752.f), uy(0.f, 480.f);
  std::normal_distribution<float> nd(0.f, 1.f);
  Features f;
  f.descriptor_dim = dim;
  f.image_width = 752;
  f.image_height = 480;
  for (int i = 0; i < n; ++i) {
    f.keypoints.emplace_back(ux(rng), uy(rng));
    f.scores.push_back(1.f);
    float norm = 0;
    for (int j = 0; j < dim; ++j) {
      f.descriptors.push_back(nd(rng));
      norm += f.descriptors.back() * f.descriptors.back();
    }
    for (int j = 0; j < dim; ++j) f.descriptors[f.descriptors.size() - dim + j] /= std::sqrt(norm);
  }
  return f;
}

void reportMatching(benchmark::State& state, LightGlue& glue, const Features& a, const Features& b) {
  MatchResult result;
  glue.match(a, b, result);
  glue.match(a, b, result);
  const std::size_t buffers = glue.bufferAllocations();
  const long allocs0 = g_allocations.load(), faults0 = minorFaults();
  double gflop = 0;
  for (auto _ : state) {
    glue.match(a, b, result);
    gflop += glue.lastGflop();
  }
  const double frames = static_cast<double>(state.iterations());
  state.counters["GFLOP"] = gflop / frames;
  state.counters["GFLOP/s"] = benchmark::Counter(gflop, benchmark::Counter::kIsRate);
  state.counters["matches"] = static_cast<double>(result.matches.size());
  state.counters["layers"] = result.stop_layer;
  state.counters["allocs/frame"] = static_cast<double>(g_allocations.load() - allocs0) / frames;
  state.counters["page_faults/frame"] = static_cast<double>(minorFaults() - faults0) / frames;
  state.counters["buffer_reallocs"] = static_cast<double>(glue.bufferAllocations() - buffers);
  state.counters["fp32_peak_GFLOP/s"] = peak().fp32;
}

void BM_LightGlueOfficialSize(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  LightGlueConfig config;  // 9 layers, 256-d, 4 heads
  config.depth_confidence = -1;
  config.width_confidence = -1;
  LightGlue glue(randomLightGlue(), config);
  const Features a = randomFeatures(n, 256, 3), b = randomFeatures(n, 256, 4);
  reportMatching(state, glue, a, b);
  state.SetLabel(fmt::format("random weights, full depth and width, {} + {} keypoints", n, n));
}
BENCHMARK(BM_LightGlueOfficialSize)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

/// LighterGlue-L3 (real weights) on XFeat keypoints of two consecutive V1_01 frames.
void BM_LighterGlueL3RealFrames(benchmark::State& state) {
  const fs::path lg = fs::temp_directory_path() / "supervins_bench_lighterglue_L3.safetensors";
  const fs::path xf = fs::temp_directory_path() / "supervins_bench_xfeat.safetensors";
  const fs::path weights = sharedDir() / "weights/xfeat_lightglue_onnx";
  if (!fs::exists(lg) || !fs::exists(xf)) {
    const std::string script =
        (fs::path(__FILE__).parent_path().parent_path().parent_path() / "training/onnx_to_safetensors.py").string();
    const std::string cmd = "/usr/bin/python3 " + script + " " + (weights / "lighterglue_L3.onnx").string() + " " +
                            lg.string() + " >/dev/null && /usr/bin/python3 " + script + " " +
                            (weights / "xfeat_1024_640x360.onnx").string() + " " + xf.string() + " >/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      state.SkipWithError("needs ../shared/weights and python3-onnx");
      return;
    }
  }
  const int n = static_cast<int>(state.range(0));
  XFeatConfig xconfig;
  xconfig.max_keypoints = n;
  XFeat xfeat(xf, xconfig);
  const fs::path data = sharedDir() / "data/real/kimera_micro_euroc_V1_01/mav0/cam0/data";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(data)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const Features a = xfeat.detectAndDescribe(cv::imread(files.at(20).string(), cv::IMREAD_GRAYSCALE));
  const Features b = xfeat.detectAndDescribe(cv::imread(files.at(21).string(), cv::IMREAD_GRAYSCALE));
  LightGlue glue(lg, LightGlueConfig::fromWeights(lg));
  reportMatching(state, glue, a, b);
  state.SetLabel(fmt::format("LighterGlue-L3, XFeat on V1_01 frames 20/21, {} + {} keypoints", a.size(), b.size()));
}
BENCHMARK(BM_LighterGlueL3RealFrames)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Adaptive depth and width against full depth, with trained weights that have confidence heads.
void BM_LightGlueAdaptive(benchmark::State& state) {
  const char* lg = std::getenv("SUPERVINS_LIGHTGLUE_WEIGHTS");
  const char* sp = std::getenv("SUPERVINS_SUPERPOINT_WEIGHTS");
  if (lg == nullptr || sp == nullptr) {
    state.SkipWithError("set SUPERVINS_LIGHTGLUE_WEIGHTS and SUPERVINS_SUPERPOINT_WEIGHTS to trained weights");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  const bool adaptive = state.range(1) == 1;
  auto spc = SuperPointConfig::fromWeights(sp);
  spc.max_keypoints = n;
  SuperPoint net(sp, spc);
  const fs::path data = sharedDir() / "data/real/kimera_micro_euroc_V1_01/mav0/cam0/data";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(data)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const Features a = net.detectAndDescribe(cv::imread(files.at(20).string(), cv::IMREAD_GRAYSCALE));
  const Features b = net.detectAndDescribe(cv::imread(files.at(21).string(), cv::IMREAD_GRAYSCALE));
  auto config = LightGlueConfig::fromWeights(lg);
  if (!adaptive) {
    config.depth_confidence = -1;
    config.width_confidence = -1;
  }
  LightGlue glue(lg, config);
  reportMatching(state, glue, a, b);
  state.SetLabel(fmt::format("{} on V1_01 frames 20/21", adaptive ? "adaptive" : "full depth"));
}
BENCHMARK(BM_LightGlueAdaptive)
    ->Args({256, 0})
    ->Args({256, 1})
    ->Args({512, 0})
    ->Args({512, 1})
    ->Args({1024, 0})
    ->Args({1024, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_XFeat(benchmark::State& state) {
  const fs::path xf = fs::temp_directory_path() / "supervins_bench_xfeat.safetensors";
  if (!fs::exists(xf)) {
    state.SkipWithError("run BM_LighterGlueL3RealFrames first (converts the XFeat weights)");
    return;
  }
  XFeatConfig config;
  config.max_keypoints = 1024;
  XFeat xfeat(xf, config);
  const cv::Mat image = benchImage(752, 480);
  Features f;
  xfeat.detectAndDescribe(image, f);
  xfeat.detectAndDescribe(image, f);
  const long allocs0 = g_allocations.load();
  for (auto _ : state) xfeat.detectAndDescribe(image, f);
  state.counters["allocs/frame"] =
      static_cast<double>(g_allocations.load() - allocs0) / static_cast<double>(state.iterations());
  state.counters["conv_GFLOP"] = xfeat.convGflop();
  state.SetLabel(fmt::format("752x480 (network at 736x480), {} keypoints", f.size()));
}
BENCHMARK(BM_XFeat)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
