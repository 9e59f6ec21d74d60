#include "supervins/nn/lightglue.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/nn/compute_threads.h"
#include "supervins/nn/safetensors.h"
#include "supervins/nn/sequence_ops.h"

namespace supervins::nn {

namespace {

/// Point counts are rounded up to this so that the matmul primitive cache stays small; padded
/// rows are kept finite (zeroed storage, softmax weights of 0) and never reach the outputs.
constexpr int kRowBucket = 64;
/// Scores of one attention block of query rows (LightGlue::attend): 512 KB stays in the dev
/// machine's 1 MB L2 together with a head's keys and values (128 query rows at 1024 keys; all
/// rows at up to 362 keys, in one block).
constexpr std::int64_t kScoreBlockBytes = 512 * 1024;
int padRows(int n) {
  return std::max(kRowBucket, (n + kRowBucket - 1) / kRowBucket * kRowBucket);
}

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix, 0, Eigen::OuterStride<>>;

/// Regroups Wqkv's output rows from the official (head, head_dim, 3) interleaving to
/// [q | k | v] with each head's head_dim channels contiguous: new row t*D + h*hd + j takes old
/// row h*hd*3 + j*3 + t.
LinearWeights regroupQkv(const LinearWeights& w, int heads, int head_dim) {
  const int d = heads * head_dim;
  LinearWeights out = w;
  for (int t = 0; t < 3; ++t)
    for (int h = 0; h < heads; ++h)
      for (int j = 0; j < head_dim; ++j) {
        const std::size_t to = static_cast<std::size_t>(t * d + h * head_dim + j);
        const std::size_t from = static_cast<std::size_t>(h * head_dim * 3 + j * 3 + t);
        std::copy_n(w.weight.begin() + static_cast<std::ptrdiff_t>(from * w.in), w.in,
                    out.weight.begin() + static_cast<std::ptrdiff_t>(to * w.in));
        out.bias[to] = w.bias[from];
      }
  return out;
}

/// Two Linear layers on the same input stacked into one: output [first | second].
LinearWeights stackOutputs(const LinearWeights& first, const LinearWeights& second) {
  LinearWeights out;
  out.in = first.in;
  out.out = first.out + second.out;
  out.weight = first.weight;
  out.weight.insert(out.weight.end(), second.weight.begin(), second.weight.end());
  out.bias = first.bias;
  out.bias.insert(out.bias.end(), second.bias.begin(), second.bias.end());
  return out;
}

int layerCount(const SafetensorsFile& file) {
  int layers = 0;
  while (file.has(fmt::format("transformers.{}.self_attn.Wqkv.weight", layers))) ++layers;
  return layers;
}

}  // namespace

LightGlueConfig LightGlueConfig::fromWeights(const std::filesystem::path& weights) {
  const auto file = SafetensorsFile::open(weights);
  LightGlueConfig config;
  config.n_layers = layerCount(file);
  if (config.n_layers == 0)
    throw InputError(weights.string(), 0, "missing tensor 'transformers.0.self_attn.Wqkv.weight'");
  const auto& out_proj = file.entry("transformers.0.self_attn.out_proj.weight");
  if (out_proj.shape.size() != 2)
    throw InputError(weights.string(), 0, "tensor 'transformers.0.self_attn.out_proj.weight' is not 2-d");
  config.descriptor_dim = static_cast<int>(out_proj.shape[0]);
  const auto& wr = file.entry("posenc.Wr.weight");
  if (wr.shape.size() != 2 || wr.shape[0] == 0)
    throw InputError(weights.string(), 0, "tensor 'posenc.Wr.weight' is not [head_dim/2, 2]");
  config.num_heads = config.descriptor_dim / static_cast<int>(2 * wr.shape[0]);
  config.input_dim = file.has("input_proj.weight") ? static_cast<int>(file.entry("input_proj.weight").shape.back())
                                                   : config.descriptor_dim;
  // Files without the confidence heads (e.g. an export truncated to its first layers) can only
  // run at full depth and width.
  if (config.n_layers > 1 && !file.has("token_confidence.0.token.0.weight")) config.depth_confidence = -1;
  if (config.n_layers > 1 && !file.has("log_assignment.0.matchability.weight")) config.width_confidence = -1;
  return config;
}

LightGlue::LightGlue(const std::filesystem::path& weights, const LightGlueConfig& config) : config_(config) {
  const int d = config.descriptor_dim;
  if (config.num_heads <= 0 || d % config.num_heads != 0 || (d / config.num_heads) % 2 != 0)
    throw std::invalid_argument("LightGlue: descriptor_dim must split into an even head size");
  if (config.n_layers <= 0) throw std::invalid_argument("LightGlue: n_layers must be positive");
  head_dim_ = d / config.num_heads;
  const auto file = SafetensorsFile::open(weights);
  has_input_proj_ = config.input_dim != d;
  if (has_input_proj_) input_proj_ = loadLinear(file, "input_proj", d, config.input_dim);
  posenc_ = file.floats("posenc.Wr.weight", {head_dim_ / 2, 2});
  const bool adaptive_depth = config.depth_confidence > 0;
  const bool adaptive_width = config.width_confidence > 0;
  layers_.resize(static_cast<std::size_t>(config.n_layers));
  for (int i = 0; i < config.n_layers; ++i) {
    auto& l = layers_[static_cast<std::size_t>(i)];
    const std::string s = fmt::format("transformers.{}.self_attn.", i),
                      c = fmt::format("transformers.{}.cross_attn.", i);
    l.wqkv = regroupQkv(loadLinear(file, s + "Wqkv", 3 * d, d), config.num_heads, head_dim_);
    l.out_proj = loadLinear(file, s + "out_proj", d, d);
    l.self_ffn0 = loadLinear(file, s + "ffn.0", 2 * d, 2 * d);
    l.self_ln_gamma = file.floats(s + "ffn.1.weight", {2 * d});
    l.self_ln_beta = file.floats(s + "ffn.1.bias", {2 * d});
    l.self_ffn3 = loadLinear(file, s + "ffn.3", d, 2 * d);
    l.cross_qkv = stackOutputs(loadLinear(file, c + "to_qk", d, d), loadLinear(file, c + "to_v", d, d));
    l.to_out = loadLinear(file, c + "to_out", d, d);
    l.cross_ffn0 = loadLinear(file, c + "ffn.0", 2 * d, 2 * d);
    l.cross_ln_gamma = file.floats(c + "ffn.1.weight", {2 * d});
    l.cross_ln_beta = file.floats(c + "ffn.1.bias", {2 * d});
    l.cross_ffn3 = loadLinear(file, c + "ffn.3", d, 2 * d);
    const bool last = i == config.n_layers - 1;
    if (last || adaptive_depth || adaptive_width) {
      l.has_assignment = true;
      l.final_proj = loadLinear(file, fmt::format("log_assignment.{}.final_proj", i), d, d);
      l.matchability = loadLinear(file, fmt::format("log_assignment.{}.matchability", i), 1, d);
    }
    if (!last && adaptive_depth) {
      l.has_token = true;
      l.token = loadLinear(file, fmt::format("token_confidence.{}.token.0", i), 1, d);
    }
  }
  for (int i = 0; i < config.n_layers; ++i) {
    const double t = 0.8 + 0.1 * std::exp(-4.0 * i / config.n_layers);
    confidence_thresholds_.push_back(static_cast<float>(std::clamp(t, 0.0, 1.0)));
  }
}

std::size_t LightGlue::bufferAllocations() const {
  std::size_t n = sim_.allocations() + column_scores_.allocations() + mdesc0_.allocations() + mdesc1_.allocations() +
                  log_assignment_.allocations() + z0_.allocations() + z1_.allocations();
  for (const auto& s : state_) {
    for (const Tensor* t : {&s.input, &s.x, &s.cos, &s.sin, &s.cat, &s.hidden, &s.qkv, &s.q, &s.k, &s.v, &s.context,
                            &s.merged, &s.message, &s.token, &s.matchability, &s.key_mask})
      n += t->allocations();
  }
  return n + gemm_.cachedPrimitives() + gemm_.scratchpadAllocations() + softmax_.cachedPrimitives();
}

void LightGlue::reserve(int n0, int n1) {
  const int d = config_.descriptor_dim;
  for (int i = 0; i < 2; ++i) {
    ImageState& s = state_[i];
    const int p = padRows(i == 0 ? n0 : n1);
    s.input.resize({p, config_.input_dim});
    s.x.resize({p, d});
    s.cos.resize({p, head_dim_});
    s.sin.resize({p, head_dim_});
    s.cat.resize({p, 2 * d});
    s.hidden.resize({p, 2 * d});
    s.qkv.resize({p, 3 * d});
    s.q.resize({config_.num_heads, p, head_dim_});
    s.k.resize({config_.num_heads, p, head_dim_});
    s.v.resize({config_.num_heads, p, head_dim_});
    s.context.resize({config_.num_heads, p, head_dim_});
    s.merged.resize({p, d});
    s.message.resize({p, d});
    s.token.resize({p});
    s.key_mask.resize({p});
    s.matchability.resize({p});
  }
  const int p0 = padRows(n0), p1 = padRows(n1);
  const int pm = std::max(p0, p1);
  sim_.resize({pm, pm});
  column_scores_.resize({p0, p1});
  mdesc0_.resize({p0, d});
  mdesc1_.resize({p1, d});
  log_assignment_.resize({n0 + 1, n1 + 1});
  z0_.resize({p0});
  z1_.resize({p1});
}

void LightGlue::linear(const float* x, std::int64_t rows, std::int64_t ldx, const LinearWeights& w, float* y,
                       std::int64_t ldy) {
  gemm_.run(rows, w.out, w.in, x, ldx, false, w.weight.data(), w.in, true, y, ldy, w.bias.data());
  last_flops_ += 2.0 * static_cast<double>(rows) * w.out * w.in;
}

void LightGlue::ffn(const LinearWeights& w0, const std::vector<float>& gamma, const std::vector<float>& beta,
                    const LinearWeights& w3, ImageState& s) {
  const int d = config_.descriptor_dim;
  const std::int64_t p = padRows(s.n);
  // cat = [x, message]: copied so that every product reads and writes dense matrices.
  for (std::int64_t r = 0; r < p; ++r) {
    std::memcpy(s.cat.data() + r * 2 * d, s.x.data() + r * d, sizeof(float) * d);
    std::memcpy(s.cat.data() + r * 2 * d + d, s.message.data() + r * d, sizeof(float) * d);
  }
  linear(s.cat.data(), p, 2 * d, w0, s.hidden.data(), 2 * d);
  layerNormRows(s.hidden.data(), p, 2 * d, 2 * d, gamma.data(), beta.data());
  geluRows(s.hidden.data(), p, 2 * d, 2 * d);
  linear(s.hidden.data(), p, 2 * d, w3, s.message.data(), d);
  Eigen::Map<Eigen::ArrayXf>(s.x.data(), p * d) += Eigen::Map<const Eigen::ArrayXf>(s.message.data(), p * d);
}

void LightGlue::updateKeyMask(ImageState& s) {
  // Added to the attention scores of padded keys: exp(-1e30 - max) underflows to the zero weight
  // that a softmax over the real points alone gives them.
  constexpr float kMasked = -1e30f;
  const int p = padRows(s.n);
  std::fill(s.key_mask.data(), s.key_mask.data() + s.n, 0.f);
  std::fill(s.key_mask.data() + s.n, s.key_mask.data() + p, kMasked);
}

void LightGlue::attend(std::int64_t queries, const float* q, std::int64_t keys, const float* k, const float* v,
                       const float* key_mask, float scale, float* out) {
  // In blocks of query rows, so that a block's scores (at most kScoreBlockBytes) stay in the L2 cache
  // from the product through the softmax to the product with v, instead of a queries x keys
  // matrix streamed through memory three times.
  const int hd = head_dim_;
  // A multiple of the row bucket, so that the blocks' shapes (and cached primitives) stay few.
  const std::int64_t fit = kScoreBlockBytes / (keys * static_cast<std::int64_t>(sizeof(float)));
  const std::int64_t block = std::max<std::int64_t>(kRowBucket, fit / kRowBucket * kRowBucket);
  for (std::int64_t r0 = 0; r0 < queries; r0 += block) {
    const std::int64_t rows = std::min<std::int64_t>(block, queries - r0);
    gemm_.run(rows, keys, hd, q + r0 * hd, hd, false, k, hd, true, sim_.data(), keys, nullptr, scale, key_mask);
    softmax_.run(sim_.data(), rows, keys);
    gemm_.run(rows, hd, keys, sim_.data(), keys, false, v, hd, false, out + r0 * hd, hd);
  }
}

void LightGlue::selfBlock(const LayerWeights& lw, ImageState& s) {
  const int d = config_.descriptor_dim, hd = head_dim_, heads = config_.num_heads;
  const std::int64_t p = padRows(s.n);
  const std::int64_t stride = p * hd;  // one head's [p x hd] block
  linear(s.x.data(), p, d, lw.wqkv, s.qkv.data(), 3 * d);
  // Wqkv's rows are regrouped to [q | k | v] (regroupQkv): heads split by copies, q and k rotated.
  splitHeads(s.qkv.data(), p, 3 * d, heads, hd, s.q.data(), stride, s.cos.data(), s.sin.data());
  splitHeads(s.qkv.data() + d, p, 3 * d, heads, hd, s.k.data(), stride, s.cos.data(), s.sin.data());
  splitHeads(s.qkv.data() + 2 * d, p, 3 * d, heads, hd, s.v.data(), stride);
  const float scale = 1.f / std::sqrt(static_cast<float>(hd));
  updateKeyMask(s);
  for (int h = 0; h < heads; ++h) {
    attend(p, s.q.data() + h * stride, p, s.k.data() + h * stride, s.v.data() + h * stride, s.key_mask.data(), scale,
           s.context.data() + h * stride);
    last_flops_ += 4.0 * s.n * s.n * hd;
  }
  mergeHeads(s.context.data(), p, heads, hd, stride, s.merged.data(), d);
  linear(s.merged.data(), p, d, lw.out_proj, s.message.data(), d);
  ffn(lw.self_ffn0, lw.self_ln_gamma, lw.self_ln_beta, lw.self_ffn3, s);
}

void LightGlue::crossBlock(const LayerWeights& lw) {
  const int d = config_.descriptor_dim, hd = head_dim_, heads = config_.num_heads;
  ImageState& s0 = state_[0];
  ImageState& s1 = state_[1];
  const std::int64_t p0 = padRows(s0.n), p1 = padRows(s1.n);
  for (ImageState* s : {&s0, &s1}) {
    const std::int64_t p = padRows(s->n);
    linear(s->x.data(), p, d, lw.cross_qkv, s->qkv.data(), 2 * d);  // [qk | v]
    splitHeads(s->qkv.data(), p, 2 * d, heads, hd, s->q.data(), p * hd);
    splitHeads(s->qkv.data() + d, p, 2 * d, heads, hd, s->v.data(), p * hd);
  }
  updateKeyMask(s0);
  updateKeyMask(s1);
  const float scale = 1.f / std::sqrt(static_cast<float>(hd));
  for (int h = 0; h < heads; ++h) {
    const float* qk0 = s0.q.data() + h * p0 * hd;
    const float* qk1 = s1.q.data() + h * p1 * hd;
    // Both directions from their own product: the scores of image 1 attending to image 0 are the
    // transpose of the first, recomputed (hd-deep, cheap) so that every operand stays dense and
    // runs on oneDNN's brgemm kernels (a transposed operand takes the jit-gemm path, matmul.h).
    attend(p0, qk0, p1, qk1, s1.v.data() + h * p1 * hd, s1.key_mask.data(), scale, s0.context.data() + h * p0 * hd);
    attend(p1, qk1, p0, qk0, s0.v.data() + h * p0 * hd, s0.key_mask.data(), scale, s1.context.data() + h * p1 * hd);
    last_flops_ += 6.0 * s0.n * s1.n * hd;
  }
  for (ImageState* s : {&s0, &s1}) {
    const std::int64_t p = padRows(s->n);
    mergeHeads(s->context.data(), p, heads, hd, p * hd, s->merged.data(), d);
    linear(s->merged.data(), p, d, lw.to_out, s->message.data(), d);
    ffn(lw.cross_ffn0, lw.cross_ln_gamma, lw.cross_ln_beta, lw.cross_ffn3, *s);
  }
}

void LightGlue::prune(int layer, ImageState& s, std::vector<int>& index, bool have_token) {
  const auto& lw = layers_[static_cast<std::size_t>(layer)];
  const int d = config_.descriptor_dim;
  const float min_matchability = static_cast<float>(1.0 - static_cast<double>(config_.width_confidence));
  const float threshold = confidence_thresholds_[static_cast<std::size_t>(layer)];
  const Eigen::Map<const Eigen::VectorXf> w(lw.matchability.weight.data(), d);
  int kept = 0;
  for (int r = 0; r < s.n; ++r) {
    const float z = Eigen::Map<const Eigen::RowVectorXf>(s.x.data() + static_cast<std::int64_t>(r) * d, d).dot(w) +
                    lw.matchability.bias[0];
    const bool keep =
        sigmoid(z) > min_matchability || (have_token && s.token[static_cast<std::size_t>(r)] <= threshold);
    if (!keep) continue;
    if (kept != r) {
      std::memcpy(s.x.data() + static_cast<std::int64_t>(kept) * d, s.x.data() + static_cast<std::int64_t>(r) * d,
                  sizeof(float) * d);
      std::memcpy(s.cos.data() + static_cast<std::int64_t>(kept) * head_dim_,
                  s.cos.data() + static_cast<std::int64_t>(r) * head_dim_, sizeof(float) * head_dim_);
      std::memcpy(s.sin.data() + static_cast<std::int64_t>(kept) * head_dim_,
                  s.sin.data() + static_cast<std::int64_t>(r) * head_dim_, sizeof(float) * head_dim_);
      index[static_cast<std::size_t>(kept)] = index[static_cast<std::size_t>(r)];
    }
    ++kept;
  }
  s.n = kept;
  index.resize(static_cast<std::size_t>(kept));
}

void LightGlue::assignment(const LayerWeights& lw) {
  const int d = config_.descriptor_dim;
  ImageState& s0 = state_[0];
  ImageState& s1 = state_[1];
  const int n0 = s0.n, n1 = s1.n;
  const std::int64_t p0 = padRows(n0), p1 = padRows(n1);
  linear(s0.x.data(), p0, d, lw.final_proj, mdesc0_.data(), d);
  linear(s1.x.data(), p1, d, lw.final_proj, mdesc1_.data(), d);
  // (a / d^0.25) . (b / d^0.25) = a . b / sqrt(d)
  gemm_.run(p0, p1, d, mdesc0_.data(), d, false, mdesc1_.data(), d, true, sim_.data(), p1, nullptr,
            1.f / std::sqrt(static_cast<float>(d)));
  last_flops_ += 2.0 * n0 * n1 * d;
  const Eigen::Map<const Eigen::VectorXf> w(lw.matchability.weight.data(), d);
  for (int r = 0; r < n0; ++r)
    z0_[static_cast<std::size_t>(r)] =
        Eigen::Map<const Eigen::RowVectorXf>(s0.x.data() + static_cast<std::int64_t>(r) * d, d).dot(w) +
        lw.matchability.bias[0];
  for (int r = 0; r < n1; ++r)
    z1_[static_cast<std::size_t>(r)] =
        Eigen::Map<const Eigen::RowVectorXf>(s1.x.data() + static_cast<std::int64_t>(r) * d, d).dot(w) +
        lw.matchability.bias[0];

  log_assignment_.resize({n0 + 1, n1 + 1});
  float* la = log_assignment_.data();
  const std::int64_t ld = n1 + 1;
  // scores0 into la, scores1 into column_scores_, then la = (s0 + s1) + (lz0 + lz1).
  logSoftmaxRows(sim_.data(), n0, n1, p1, la, ld);
  logSoftmaxColumns(sim_.data(), n0, n1, p1, column_scores_.data(), p1);
  // The dustbin row first, then z1 becomes log(sigmoid(z1)) in place: one log-sigmoid per point
  // instead of one per assignment entry.
  for (int j = 0; j < n1; ++j) {
    const float z = z1_[static_cast<std::size_t>(j)];
    la[n0 * ld + j] = logSigmoid(-z);
    z1_[static_cast<std::size_t>(j)] = logSigmoid(z);
  }
  const float* lz1 = z1_.data();
  for (int i = 0; i < n0; ++i) {
    const float lz0 = logSigmoid(z0_[static_cast<std::size_t>(i)]);
    float* row = la + i * ld;
    const float* s1row = column_scores_.data() + static_cast<std::int64_t>(i) * p1;
    for (int j = 0; j < n1; ++j) row[j] = (row[j] + s1row[j]) + (lz0 + lz1[j]);
    row[n1] = logSigmoid(-z0_[static_cast<std::size_t>(i)]);
  }
  la[n0 * ld + n1] = 0.f;
}

void LightGlue::match(const Features& f0, const Features& f1, MatchResult& out) {
  if (f0.descriptor_dim != config_.input_dim || f1.descriptor_dim != config_.input_dim) {
    throw std::invalid_argument(fmt::format("LightGlue: descriptors of size {} and {}, the weights expect {}",
                                            f0.descriptor_dim, f1.descriptor_dim, config_.input_dim));
  }
  match(f0.keypoints, f0.descriptors.data(), {f0.image_width, f0.image_height}, f1.keypoints, f1.descriptors.data(),
        {f1.image_width, f1.image_height}, out);
}

MatchResult LightGlue::match(const Features& f0, const Features& f1) {
  MatchResult out;
  match(f0, f1, out);
  return out;
}

void LightGlue::match(std::span<const Eigen::Vector2f> keypoints0, const float* descriptors0, Eigen::Vector2i size0,
                      std::span<const Eigen::Vector2f> keypoints1, const float* descriptors1, Eigen::Vector2i size1,
                      MatchResult& out) {
  const ComputeThreads threads(config_.threads);
  out.matches.clear();
  out.stop_layer = 0;
  last_flops_ = 0;
  const int m = static_cast<int>(keypoints0.size()), n = static_cast<int>(keypoints1.size());
  out.kept0 = m;
  out.kept1 = n;
  reserve(m, n);
  const int d = config_.descriptor_dim;
  const std::span<const Eigen::Vector2f> kpts[2] = {keypoints0, keypoints1};
  const float* descs[2] = {descriptors0, descriptors1};
  const Eigen::Vector2i sizes[2] = {size0, size1};
  for (int i = 0; i < 2; ++i) {
    ImageState& s = state_[i];
    s.n = static_cast<int>(kpts[i].size());
    index_[i].resize(static_cast<std::size_t>(s.n));
    for (int r = 0; r < s.n; ++r) index_[i][static_cast<std::size_t>(r)] = r;
    if (s.n == 0) continue;
    const float* desc = descs[i];
    if (has_input_proj_) {
      // Staged into a padded buffer so that the product has a bucketed (cached) shape.
      std::memcpy(s.input.data(), desc, sizeof(float) * static_cast<std::size_t>(s.n) * config_.input_dim);
      linear(s.input.data(), padRows(s.n), config_.input_dim, input_proj_, s.x.data(), d);
    } else {
      std::memcpy(s.x.data(), desc, sizeof(float) * static_cast<std::size_t>(s.n) * d);
    }
    // Keypoints centred and scaled by half the longer side, then the Fourier features.
    const Eigen::Vector2f wh = sizes[i].cast<float>();
    const Eigen::Vector2f shift = wh / 2.f;
    const float scale = wh.maxCoeff() / 2.f;
    for (int r = 0; r < s.n; ++r) {
      const Eigen::Vector2f k = (kpts[i][static_cast<std::size_t>(r)] - shift) / scale;
      float* c = s.cos.data() + static_cast<std::int64_t>(r) * head_dim_;
      float* sn = s.sin.data() + static_cast<std::int64_t>(r) * head_dim_;
      for (int j = 0; j < head_dim_ / 2; ++j) {
        const float proj =
            k.x() * posenc_[static_cast<std::size_t>(2 * j)] + k.y() * posenc_[static_cast<std::size_t>(2 * j + 1)];
        c[2 * j] = c[2 * j + 1] = std::cos(proj);
        sn[2 * j] = sn[2 * j + 1] = std::sin(proj);
      }
    }
  }

  const bool early_stop = config_.depth_confidence > 0;
  const bool pruning = config_.width_confidence > 0;
  int layer = 0;
  for (layer = 0; layer < config_.n_layers; ++layer) {
    if (state_[0].n == 0 || state_[1].n == 0) break;
    const auto& lw = layers_[static_cast<std::size_t>(layer)];
    selfBlock(lw, state_[0]);
    selfBlock(lw, state_[1]);
    crossBlock(lw);
    if (layer == config_.n_layers - 1) continue;
    if (early_stop) {
      const float threshold = confidence_thresholds_[static_cast<std::size_t>(layer)];
      int unconfident = 0;
      for (ImageState& s : state_) {
        const Eigen::Map<const Eigen::VectorXf> w(lw.token.weight.data(), d);
        for (int r = 0; r < s.n; ++r) {
          const float t =
              sigmoid(Eigen::Map<const Eigen::RowVectorXf>(s.x.data() + static_cast<std::int64_t>(r) * d, d).dot(w) +
                      lw.token.bias[0]);
          s.token[static_cast<std::size_t>(r)] = t;
          if (t < threshold) ++unconfident;
        }
      }
      const float ratio_confident = 1.f - static_cast<float>(unconfident) / static_cast<float>(m + n);
      if (ratio_confident > config_.depth_confidence) break;
    }
    if (pruning) {
      for (int i = 0; i < 2; ++i)
        if (state_[i].n > config_.pruning_min_keypoints) prune(layer, state_[i], index_[i], early_stop);
    }
  }
  const int final_layer = std::min(layer, config_.n_layers - 1);
  out.stop_layer = final_layer + 1;
  out.kept0 = state_[0].n;
  out.kept1 = state_[1].n;
  if (state_[0].n == 0 || state_[1].n == 0) {
    log_assignment_.resize({0});
    return;
  }
  assignment(layers_[static_cast<std::size_t>(final_layer)]);

  // Mutual nearest neighbours of the assignment (first index on ties, as torch.max).
  const int n0 = state_[0].n, n1 = state_[1].n;
  const float* la = log_assignment_.data();
  const std::int64_t ld = n1 + 1;
  keep_.assign(static_cast<std::size_t>(n1), 0);  // best row of each column
  for (int j = 0; j < n1; ++j) {
    int best = 0;
    for (int i = 1; i < n0; ++i)
      if (la[i * ld + j] > la[best * ld + j]) best = i;
    keep_[static_cast<std::size_t>(j)] = best;
  }
  for (int i = 0; i < n0; ++i) {
    const float* row = la + i * ld;
    const int best = static_cast<int>(std::max_element(row, row + n1) - row);
    if (keep_[static_cast<std::size_t>(best)] != i) continue;
    const float score = std::exp(row[best]);
    if (!(score > config_.filter_threshold)) continue;
    out.matches.push_back({index_[0][static_cast<std::size_t>(i)], index_[1][static_cast<std::size_t>(best)], score});
  }
}

}  // namespace supervins::nn
