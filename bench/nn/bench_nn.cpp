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
// Time is reported twice: wall time (what a caller waits) and process CPU time. On a shared
// machine the wall time mostly measures the scheduler's share, so rates and "% of peak" are
// computed from CPU time on both sides (network and GEMM peak), which the load barely moves.
// Threads per network call: $SUPERVINS_NN_THREADS (default 1, as the networks' configs).
//
//   ./build/bin/bench_nn --benchmark_min_time=2 --benchmark_repetitions=3

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <random>
#include <set>
#include <utility>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <oneapi/dnnl/dnnl.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "supervins/nn/compute_threads.h"
#include "supervins/nn/conv_graph.h"
#include "supervins/nn/lightglue.h"
#include "supervins/nn/row_softmax.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/sequence_ops.h"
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

double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Compute threads per network call (and for the GEMM peak): $SUPERVINS_NN_THREADS, default 1.
int benchThreads() {
  const char* env = std::getenv("SUPERVINS_NN_THREADS");
  return env != nullptr ? std::max(1, std::atoi(env)) : 1;
}

/// Wall and CPU seconds of one call of f, averaged over `repeats`.
struct Seconds {
  double wall = 0, cpu = 0;
};
Seconds secondsOf(const std::function<void()>& f, int repeats) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpuSeconds();
  for (int i = 0; i < repeats; ++i) f();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats,
          (cpuSeconds() - c0) / repeats};
}

/// GEMM peak through oneDNN's matmul, 1024^3, with the networks' thread count: best of 7 runs,
/// by wall time and by CPU time. Measured once per process.
struct Peak {
  double fp32 = 0, bf16 = 0;          ///< GFLOP per wall second
  double fp32_cpu = 0, bf16_cpu = 0;  ///< GFLOP per CPU second
};
const Peak& peak() {
  static const Peak p = [] {
    const ComputeThreads threads(benchThreads());
    Peak result;
    dnnl::engine engine(dnnl::engine::kind::cpu, 0);
    dnnl::stream stream(engine);
    using dt = dnnl::memory::data_type;
    using tag = dnnl::memory::format_tag;
    const int n = 1024;
    for (const dt type : {dt::f32, dt::bf16}) {
      const dnnl::memory::desc a({n, n}, type, tag::ab), b({n, n}, type, tag::any), c({n, n}, dt::f32, tag::ab);
      dnnl::matmul::primitive_desc pd;
      try {
        pd = dnnl::matmul::primitive_desc(dnnl::matmul::desc(a, b, c), engine);
      } catch (const dnnl::error&) {
        if (type == dt::f32) throw;
        continue;  // no bf16 matmul on this CPU (AVX2 only): its peak stays 0 and its rows are skipped
      }
      dnnl::matmul mm(pd);
      dnnl::memory ma(a, engine), mb(pd.weights_desc(), engine), mc(c, engine);
      const std::unordered_map<int, dnnl::memory> args{{DNNL_ARG_SRC, ma}, {DNNL_ARG_WEIGHTS, mb}, {DNNL_ARG_DST, mc}};
      double best_wall = 1e9, best_cpu = 1e9;
      for (int r = 0; r < 7; ++r) {
        const Seconds t = secondsOf(
            [&] {
              mm.execute(stream, args);
              stream.wait();
            },
            3);
        best_wall = std::min(best_wall, t.wall);
        best_cpu = std::min(best_cpu, t.cpu);
      }
      const double gflop = 2.0 * n * n * n * 1e-9;
      (type == dt::f32 ? result.fp32 : result.bf16) = gflop / best_wall;
      (type == dt::f32 ? result.fp32_cpu : result.bf16_cpu) = gflop / best_cpu;
    }
    return result;
  }();
  return p;
}

double loadAverage() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : -1;
}

void BM_GemmPeak(benchmark::State& state) {
  const bool bf16 = state.range(0) == 1;
  if (bf16 && peak().bf16_cpu <= 0) {
    state.SkipWithError("no bf16 matmul on this CPU (oneDNN needs AVX512-BF16, AMX or AVX512)");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(peak());
  state.counters["GFLOP/s"] = bf16 ? peak().bf16 : peak().fp32;
  state.counters["GFLOP/cpu_s"] = bf16 ? peak().bf16_cpu : peak().fp32_cpu;
  state.counters["load"] = loadAverage();
  state.SetLabel(fmt::format("{} matmul 1024^3, {} thread(s)", bf16 ? "bf16" : "fp32", benchThreads()));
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
  if (bf16 && !bf16ConvolutionsSupported()) {
    // The network would run in fp32 (ConvGraph's fallback) and the row would be mislabelled.
    state.SkipWithError("no bf16 convolutions on this CPU: the network runs in fp32 (see the fp32 row)");
    return;
  }
  SuperPointConfig config;
  config.max_keypoints = 1024;
  config.precision = bf16 ? Precision::kBf16 : Precision::kFp32;
  config.threads = benchThreads();
  SuperPoint net(randomSuperPoint(), config);
  const cv::Mat image = benchImage(width, height);
  Features features;
  net.detectAndDescribe(image, features);  // builds the graph and sizes every buffer
  net.detectAndDescribe(image, features);
  const std::size_t buffers = net.bufferAllocations();
  const long allocs0 = g_allocations.load(), faults0 = minorFaults();
  double network_ms = 0, post_ms = 0;
  const double cpu0 = cpuSeconds();
  for (auto _ : state) {
    net.detectAndDescribe(image, features);
    network_ms += net.lastNetworkMs();
    post_ms += net.lastPostprocessMs();
  }
  const double frames = static_cast<double>(state.iterations());
  const double cpu_s = (cpuSeconds() - cpu0) / frames;
  const double gflop = net.convGflop();
  state.counters["network_ms"] = network_ms / frames;
  state.counters["postprocess_ms"] = post_ms / frames;
  state.counters["cpu_ms"] = cpu_s * 1e3;
  state.counters["conv_GFLOP"] = gflop;
  // Per CPU second of the whole call (post-processing included, so a lower bound for the convs).
  state.counters["conv_GFLOP/cpu_s"] = gflop / cpu_s;
  const double roof = bf16 ? peak().bf16_cpu : peak().fp32_cpu;
  state.counters["%_of_peak"] = 100.0 * gflop / cpu_s / roof;
  state.counters["%_of_fp32_peak"] = 100.0 * gflop / cpu_s / peak().fp32_cpu;
  state.counters["load"] = loadAverage();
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
  const double cpu0 = cpuSeconds();
  for (auto _ : state) {
    glue.match(a, b, result);
    gflop += glue.lastGflop();
  }
  const double frames = static_cast<double>(state.iterations());
  const double cpu_s = (cpuSeconds() - cpu0) / frames;
  state.counters["GFLOP"] = gflop / frames;
  state.counters["cpu_ms"] = cpu_s * 1e3;
  state.counters["GFLOP/cpu_s"] = gflop / frames / cpu_s;
  state.counters["%_of_fp32_peak"] = 100.0 * gflop / frames / cpu_s / peak().fp32_cpu;
  state.counters["load"] = loadAverage();
  state.counters["matches"] = static_cast<double>(result.matches.size());
  state.counters["layers"] = result.stop_layer;
  state.counters["allocs/frame"] = static_cast<double>(g_allocations.load() - allocs0) / frames;
  state.counters["page_faults/frame"] = static_cast<double>(minorFaults() - faults0) / frames;
  state.counters["buffer_reallocs"] = static_cast<double>(glue.bufferAllocations() - buffers);
  state.counters["fp32_peak_GFLOP/cpu_s"] = peak().fp32_cpu;
}

void BM_LightGlueOfficialSize(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  LightGlueConfig config;  // 9 layers, 256-d, 4 heads
  config.depth_confidence = -1;
  config.width_confidence = -1;
  config.threads = benchThreads();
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
    // The source tree from CMake, not __FILE__: with ccache's base_dir the compiler sees a relative
    // path, and the script was then looked up relative to wherever the benchmark was started.
    const std::string script = (fs::path(SUPERVINS_SOURCE_DIR) / "training/onnx_to_safetensors.py").string();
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
  xconfig.threads = benchThreads();
  XFeat xfeat(xf, xconfig);
  const fs::path data = sharedDir() / "data/real/kimera_micro_euroc_V1_01/mav0/cam0/data";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(data)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const Features a = xfeat.detectAndDescribe(cv::imread(files.at(20).string(), cv::IMREAD_GRAYSCALE));
  const Features b = xfeat.detectAndDescribe(cv::imread(files.at(21).string(), cv::IMREAD_GRAYSCALE));
  auto lconfig = LightGlueConfig::fromWeights(lg);
  lconfig.threads = benchThreads();
  LightGlue glue(lg, lconfig);
  reportMatching(state, glue, a, b);
  state.SetLabel(fmt::format("LighterGlue-L3, XFeat on V1_01 frames 20/21, {} + {} keypoints", a.size(), b.size()));
}
BENCHMARK(BM_LighterGlueL3RealFrames)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The attention softmax, rows x rows: oneDNN's softmax primitive (what LightGlue uses) against
/// the Eigen row loop (sequence_ops.h softmaxRows), alternated within each iteration so that both
/// see the same load.
void BM_AttentionSoftmax(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const ComputeThreads threads(benchThreads());
  std::mt19937 rng(5);
  std::normal_distribution<float> nd(0.f, 3.f);
  std::vector<float> scores(static_cast<std::size_t>(n) * n), x(scores.size());
  for (float& v : scores) v = nd(rng);
  RowSoftmax onednn;
  double eigen_cpu = 0, onednn_cpu = 0;
  for (auto _ : state) {
    std::copy(scores.begin(), scores.end(), x.begin());
    double c0 = cpuSeconds();
    softmaxRows(x.data(), n, n, n, n);
    eigen_cpu += cpuSeconds() - c0;
    std::copy(scores.begin(), scores.end(), x.begin());
    c0 = cpuSeconds();
    onednn.run(x.data(), n, n);
    onednn_cpu += cpuSeconds() - c0;
    benchmark::DoNotOptimize(x.data());
  }
  const double iterations = static_cast<double>(state.iterations());
  state.counters["eigen_cpu_ms"] = eigen_cpu / iterations * 1e3;
  state.counters["onednn_cpu_ms"] = onednn_cpu / iterations * 1e3;
  state.counters["ns/element_onednn"] = onednn_cpu / iterations / (static_cast<double>(n) * n) * 1e9;
  state.counters["speedup"] = eigen_cpu / onednn_cpu;
  state.counters["load"] = loadAverage();
}
BENCHMARK(BM_AttentionSoftmax)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

/// A weights file of models/, or the path in $env.
fs::path modelFile(const char* env, const char* name) {
  const char* path = std::getenv(env);
  return path != nullptr ? fs::path(path) : fs::path(SUPERVINS_MODELS_DIR) / name;
}

/// cam0 frames of a simulator sequence: $SUPERVINS_NN_SEQUENCE, else the suite's V101_normal.
std::vector<fs::path> simulatorFrames() {
  const char* env = std::getenv("SUPERVINS_NN_SEQUENCE");
  const fs::path sequence = env != nullptr ? fs::path(env) : fs::path(SUPERVINS_SIM_SUITE_DIR) / "V101_normal";
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(sequence / "mav0/cam0/data", ec))
    if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

/// Adaptive depth and width against full depth on consecutive simulator frames, with the
/// project's trained weights (models/, confidence heads included): both run on the same pairs
/// in every iteration, so the speed-up is a ratio within one run. "retained" is the share of the
/// full-depth matches (index pairs) that the adaptive run also returns.
void BM_LightGlueAdaptiveVsFull(benchmark::State& state) {
  const fs::path lg = modelFile("SUPERVINS_LIGHTGLUE_WEIGHTS", "lightglue_supervins.safetensors");
  const fs::path sp = modelFile("SUPERVINS_SUPERPOINT_WEIGHTS", "superpoint_supervins.safetensors");
  const std::vector<fs::path> files = simulatorFrames();
  constexpr int kPairs = 10;
  if (!fs::exists(lg) || !fs::exists(sp) || files.size() < kPairs + 1) {
    state.SkipWithError(
        "needs models/*.safetensors and a simulator sequence ($SUPERVINS_NN_SEQUENCE, e.g. from "
        "`supervins sim --preset normal --duration 5 --out DIR`)");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  auto spc = SuperPointConfig::fromWeights(sp);
  spc.max_keypoints = n;
  spc.threads = benchThreads();
  SuperPoint net(sp, spc);
  // 5 s into the sequence when it is that long (past the start-up motion), else its start.
  const std::size_t first = std::min<std::size_t>(100, files.size() - kPairs - 1);
  std::vector<Features> features;
  for (int i = 0; i <= kPairs; ++i)
    features.push_back(net.detectAndDescribe(cv::imread(files[first + i].string(), cv::IMREAD_GRAYSCALE)));
  auto adaptive_config = LightGlueConfig::fromWeights(lg);
  adaptive_config.threads = benchThreads();
  if (adaptive_config.depth_confidence <= 0 && adaptive_config.width_confidence <= 0) {
    state.SkipWithError("the LightGlue weights have no confidence heads");
    return;
  }
  auto full_config = adaptive_config;
  full_config.depth_confidence = -1;
  full_config.width_confidence = -1;
  LightGlue full(lg, full_config), adaptive(lg, adaptive_config);
  std::vector<MatchResult> full_result(kPairs), adaptive_result(kPairs);
  for (int i = 0; i < kPairs; ++i) {  // warm-up: primitives of every bucketed shape
    full.match(features[i], features[i + 1], full_result[i]);
    adaptive.match(features[i], features[i + 1], adaptive_result[i]);
  }
  Seconds full_time, adaptive_time;
  for (auto _ : state) {
    const Seconds f = secondsOf(
        [&] {
          for (int i = 0; i < kPairs; ++i) full.match(features[i], features[i + 1], full_result[i]);
        },
        1);
    const Seconds a = secondsOf(
        [&] {
          for (int i = 0; i < kPairs; ++i) adaptive.match(features[i], features[i + 1], adaptive_result[i]);
        },
        1);
    full_time.wall += f.wall;
    full_time.cpu += f.cpu;
    adaptive_time.wall += a.wall;
    adaptive_time.cpu += a.cpu;
  }
  double full_matches = 0, adaptive_matches = 0, retained = 0, layers = 0, kept = 0, points = 0;
  for (int i = 0; i < kPairs; ++i) {
    std::set<std::pair<int, int>> reference;
    for (const Match& m : full_result[i].matches) reference.emplace(m.index0, m.index1);
    for (const Match& m : adaptive_result[i].matches) retained += reference.count({m.index0, m.index1});
    full_matches += static_cast<double>(full_result[i].matches.size());
    adaptive_matches += static_cast<double>(adaptive_result[i].matches.size());
    layers += adaptive_result[i].stop_layer;
    kept += adaptive_result[i].kept0 + adaptive_result[i].kept1;
    points += static_cast<double>(features[i].size() + features[i + 1].size());
  }
  const double calls = static_cast<double>(state.iterations()) * kPairs;
  state.counters["full_cpu_ms"] = full_time.cpu / calls * 1e3;
  state.counters["adaptive_cpu_ms"] = adaptive_time.cpu / calls * 1e3;
  state.counters["speedup_cpu"] = full_time.cpu / adaptive_time.cpu;
  state.counters["speedup_wall"] = full_time.wall / adaptive_time.wall;
  state.counters["full_matches"] = full_matches / kPairs;
  state.counters["adaptive_matches"] = adaptive_matches / kPairs;
  state.counters["retained"] = retained / full_matches;
  state.counters["stop_layer"] = layers / kPairs;
  state.counters["kept_share"] = kept / points;
  state.counters["load"] = loadAverage();
  state.SetLabel(fmt::format(
      "project weights, {} consecutive pairs from frame {} of {}, {:.0f} keypoints/frame", kPairs, first,
      files[first].parent_path().parent_path().parent_path().parent_path().filename().string(), points / (2 * kPairs)));
}
BENCHMARK(BM_LightGlueAdaptiveVsFull)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_XFeat(benchmark::State& state) {
  const fs::path xf = fs::temp_directory_path() / "supervins_bench_xfeat.safetensors";
  if (!fs::exists(xf)) {
    state.SkipWithError("run BM_LighterGlueL3RealFrames first (converts the XFeat weights)");
    return;
  }
  XFeatConfig config;
  config.max_keypoints = 1024;
  config.threads = benchThreads();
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
