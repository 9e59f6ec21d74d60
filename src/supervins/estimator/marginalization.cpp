#include "supervins/estimator/marginalization.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "supervins/common/so3.h"

namespace supervins {

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}  // namespace

// ---- MarginalizationPrior ------------------------------------------------------------------

MarginalizationPrior MarginalizationPrior::fromJacobian(std::vector<double*> blocks, std::vector<int> sizes,
                                                       Eigen::MatrixXd J) {
  MarginalizationPrior p;
  int offset = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    p.tangent_offsets_.push_back(offset);
    offset += tangentSizeOf(sizes[k]);
    p.x0_.push_back(Eigen::Map<const Eigen::VectorXd>(blocks[k], sizes[k]));
  }
  if (J.cols() != offset || J.rows() != offset) {
    throw std::logic_error("MarginalizationPrior::fromJacobian: J must be square over the blocks' tangent dimensions");
  }
  p.blocks_ = std::move(blocks);
  p.sizes_ = std::move(sizes);
  p.tangent_dim_ = offset;
  p.r0_ = Eigen::VectorXd::Zero(J.rows());
  p.J_ = std::move(J);
  return p;
}

bool MarginalizationPrior::contains(const double* block) const {
  return std::find(blocks_.begin(), blocks_.end(), block) != blocks_.end();
}

void MarginalizationPrior::remapBlocks(const std::function<double*(double*)>& map) {
  for (double*& b : blocks_) b = map(b);
}

void MarginalizationPrior::evaluate(double const* const* values, double* residual, double** jacobians) const {
  const int n = tangent_dim_;
  Eigen::VectorXd dx(n);
  // Per pose block, d Log(q0^-1 q Exp(d)) / d d = Jr^-1(Log(q0^-1 q)).
  std::vector<Eigen::Matrix3d> log_jacobians(blocks_.size(), Eigen::Matrix3d::Identity());
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const int off = tangent_offsets_[k];
    const int size = sizes_[k];
    const Eigen::Map<const Eigen::VectorXd> x(values[k], size);
    if (size == 7) {
      dx.segment<3>(off) = x.head<3>() - x0_[k].head<3>();
      const Eigen::Quaterniond q0(x0_[k][6], x0_[k][3], x0_[k][4], x0_[k][5]);
      const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
      const Eigen::Vector3d dtheta = so3::log(Eigen::Quaterniond(q0.conjugate() * q));
      dx.segment<3>(off + 3) = dtheta;
      log_jacobians[k] = so3::rightJacobianInverse(dtheta);
    } else {
      dx.segment(off, size) = x - x0_[k];
    }
  }
  Eigen::Map<Eigen::VectorXd>{residual, n} = r0_ + J_ * dx;
  if (jacobians == nullptr) return;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int off = tangent_offsets_[k];
    const int size = sizes_[k];
    Eigen::Map<RowMatrix> Jk(jacobians[k], n, size);
    if (size == 7) {
      Jk.leftCols<3>() = J_.middleCols<3>(off);
      Jk.middleCols<3>(3) = J_.middleCols<3>(off + 3) * log_jacobians[k];
      Jk.col(6).setZero();
    } else {
      Jk = J_.middleCols(off, size);
    }
  }
}

MarginalizationFactor::MarginalizationFactor(const MarginalizationPrior* prior) : prior_(prior) {
  set_num_residuals(prior->tangentDimension());
  for (int s : prior->blockSizes()) mutable_parameter_block_sizes()->push_back(s);
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  prior_->evaluate(parameters, residuals, jacobians);
  return true;
}

// ---- Marginalizer --------------------------------------------------------------------------

void Marginalizer::clear() { factors_.clear(); }

void Marginalizer::addFactor(std::unique_ptr<ceres::CostFunction> cost, const ceres::LossFunction* loss,
                             std::vector<double*> blocks, std::vector<int> drop) {
  if (static_cast<std::size_t>(cost->parameter_block_sizes().size()) != blocks.size()) {
    throw std::logic_error("Marginalizer::addFactor: block count does not match the cost function");
  }
  factors_.push_back(Factor{std::move(cost), loss, std::move(blocks), std::move(drop)});
}

// 1. The blocks, and which of them go. Order: independent dropped scalars (D: inverse depths),
// other dropped blocks (E), kept blocks (K).
void Marginalizer::orderBlocks() {
  Layout& L = layout_;
  L.index.clear();
  L.order.clear();
  L.info.clear();
  L.kept.clear();
  for (const Factor& f : factors_) {
    const auto& sizes = f.cost->parameter_block_sizes();
    for (std::size_t k = 0; k < f.blocks.size(); ++k) {
      auto [it, inserted] = L.index.try_emplace(f.blocks[k], static_cast<int>(L.order.size()));
      if (inserted) {
        L.order.push_back(f.blocks[k]);
        L.info.push_back(BlockInfo{sizes[k]});
      }
    }
    for (int d : f.drop) L.info[L.index[f.blocks[d]]].dropped = true;
  }
  for (const Factor& f : factors_) {
    int dropped_scalars = 0;
    for (double* b : f.blocks) {
      const BlockInfo& bi = L.info[L.index[b]];
      if (bi.dropped && bi.size == 1) ++dropped_scalars;
    }
    if (dropped_scalars > 1) {
      for (double* b : f.blocks) L.info[L.index[b]].independent_scalar = false;
    }
  }
  L.nd = L.ne = L.nk = 0;
  for (BlockInfo& bi : L.info) {
    if (!(bi.dropped && bi.size == 1)) bi.independent_scalar = false;
  }
  for (BlockInfo& bi : L.info) {
    if (bi.independent_scalar) bi.offset = L.nd++;
  }
  for (BlockInfo& bi : L.info) {
    if (bi.dropped && !bi.independent_scalar) {
      bi.offset = L.nd + L.ne;
      L.ne += tangentSizeOf(bi.size);
    }
  }
  for (std::size_t k = 0; k < L.info.size(); ++k) {
    if (!L.info[k].dropped) {
      L.info[k].offset = L.nd + L.ne + L.nk;
      L.nk += tangentSizeOf(L.info[k].size);
      L.kept.push_back(static_cast<int>(k));
    }
  }
}

// 2. Linearise every factor (robust loss applied as Ceres' corrector does) into H, b: the
// factor's Jacobian is stacked over its blocks' tangent columns, J^T J formed once and
// scattered into H.
void Marginalizer::linearise() {
  const int N = layout_.nd + layout_.ne + layout_.nk;
  dropped_dim_ = layout_.nd + layout_.ne;
  // Storage only grows, so its pages stay touched across marginalisations.
  if (H_storage_.rows() < N) {
    H_storage_.resize(N + N / 2, N + N / 2);
    b_storage_.resize(N + N / 2);
  }
  full_dim_ = N;
  H_storage_.topLeftCorner(N, N).setZero();
  b_storage_.head(N).setZero();
  for (const Factor& f : factors_) addToSystem(f);
}

void Marginalizer::addToSystem(const Factor& f) {
  auto H_full = H_storage_.topLeftCorner(full_dim_, full_dim_);
  auto b_full = b_storage_.head(full_dim_);
  const int m = f.cost->num_residuals();
  const auto& sizes = f.cost->parameter_block_sizes();
  const std::size_t nb = f.blocks.size();
  residual_buffer_.resize(m);
  if (jacobian_buffers_.size() < nb) jacobian_buffers_.resize(nb);
  jac_ptrs_.resize(nb);
  block_of_.resize(nb);
  int tf = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    jacobian_buffers_[k].resize(static_cast<std::size_t>(m * sizes[k]));
    jac_ptrs_[k] = jacobian_buffers_[k].data();
    block_of_[k] = layout_.index[f.blocks[k]];
    tf += tangentSizeOf(sizes[k]);
  }
  if (!f.cost->Evaluate(f.blocks.data(), residual_buffer_.data(), jac_ptrs_.data())) return;
  Eigen::Map<Eigen::VectorXd> r(residual_buffer_.data(), m);
  stacked_.resize(m, tf);
  for (std::size_t k = 0, col = 0; k < nb; ++k) {
    const int t = tangentSizeOf(sizes[k]);
    stacked_.middleCols(static_cast<Eigen::Index>(col), t) =
        Eigen::Map<const RowMatrix>(jac_ptrs_[k], m, sizes[k]).leftCols(t);
    col += static_cast<std::size_t>(t);
  }
  const double residual_scaling = f.loss ? applyLoss(*f.loss, r) : 1.0;
  jtj_.noalias() = stacked_.transpose() * stacked_;
  jtr_.noalias() = stacked_.transpose() * r;
  jtr_ *= residual_scaling;
  for (std::size_t a = 0, ca = 0; a < nb; ++a) {
    const BlockInfo& ia = layout_.info[block_of_[a]];
    const int ta = tangentSizeOf(ia.size);
    b_full.segment(ia.offset, ta) += jtr_.segment(static_cast<Eigen::Index>(ca), ta);
    for (std::size_t c = 0, cc = 0; c < nb; ++c) {
      const BlockInfo& ic = layout_.info[block_of_[c]];
      const int tc = tangentSizeOf(ic.size);
      H_full.block(ia.offset, ic.offset, ta, tc) +=
          jtj_.block(static_cast<Eigen::Index>(ca), static_cast<Eigen::Index>(cc), ta, tc);
      cc += static_cast<std::size_t>(tc);
    }
    ca += static_cast<std::size_t>(ta);
  }
}

double Marginalizer::applyLoss(const ceres::LossFunction& loss, const Eigen::Map<Eigen::VectorXd>& r) {
  double residual_scaling = 1.0;
  const double sq = r.squaredNorm();
  double rho[3];
  loss.Evaluate(sq, rho);
  const double sqrt_rho1 = std::sqrt(rho[1]);
  double alpha_sq_norm = 0.0;
  if (sq == 0.0 || rho[2] <= 0.0) {
    residual_scaling = sqrt_rho1;
  } else {
    const double D = 1.0 + 2.0 * sq * rho[2] / rho[1];
    const double alpha = 1.0 - std::sqrt(D);
    residual_scaling = sqrt_rho1 / (1.0 - alpha);
    alpha_sq_norm = alpha / sq;
  }
  if (alpha_sq_norm != 0.0) {
    const Eigen::RowVectorXd rtJ = r.transpose() * stacked_;
    stacked_ -= alpha_sq_norm * r * rtJ;
  }
  stacked_ *= sqrt_rho1;
  return residual_scaling;
}

// 3. Schur complement. The independent scalars (inverse depths) form a diagonal block: each is
// eliminated by a rank-1 update restricted to the few states it touches. The rest (a frame's
// pose and speed-bias) goes by a pseudo-inverse.
void Marginalizer::schurComplement(double eigen_threshold, Eigen::MatrixXd& Hkk, Eigen::VectorXd& bk) {
  const int nd = layout_.nd, ne = layout_.ne, nk = layout_.nk;
  const auto H_full = H_storage_.topLeftCorner(full_dim_, full_dim_);
  const auto b_full = b_storage_.head(full_dim_);
  const int nr = ne + nk;
  Eigen::MatrixXd Hrr = H_full.bottomRightCorner(nr, nr);
  Eigen::VectorXd br = b_full.tail(nr);
  std::vector<int> nz;
  for (int i = 0; i < nd; ++i) {
    const double d = H_full(i, i);
    if (d <= eigen_threshold) continue;  // no information: nothing to eliminate
    nz.clear();
    for (int c = 0; c < nr; ++c) {
      if (H_full(i, nd + c) != 0.0) nz.push_back(c);
    }
    const double inv = 1.0 / d;
    const double bi = b_full[i];
    for (int a : nz) {
      const double ha = H_full(i, nd + a) * inv;
      br[a] -= ha * bi;
      for (int c : nz) Hrr(a, c) -= ha * H_full(i, nd + c);
    }
  }
  Hkk = Hrr.bottomRightCorner(nk, nk);
  bk = br.tail(nk);
  if (ne > 0) {
    const Eigen::MatrixXd Hee = 0.5 * (Hrr.topLeftCorner(ne, ne) + Hrr.topLeftCorner(ne, ne).transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hee);
    const Eigen::VectorXd inv = (es.eigenvalues().array() > eigen_threshold).select(es.eigenvalues().array().inverse(), 0.0);
    const Eigen::MatrixXd Hee_inv = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    const Eigen::MatrixXd Hke = Hrr.bottomLeftCorner(nk, ne);
    Hkk.noalias() -= Hke * Hee_inv * Hke.transpose();
    const Eigen::VectorXd be = br.head(ne);
    const Eigen::VectorXd y = Hee_inv * be;
    bk.noalias() -= Hke * y;
  }
}

// 4. Factor H* = J^T J and b* = J^T r0 through its eigen-decomposition.
MarginalizationPrior Marginalizer::priorFrom(const Eigen::MatrixXd& Hkk, const Eigen::VectorXd& bk,
                                             double eigen_threshold) const {
  MarginalizationPrior prior;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hkk + Hkk.transpose()));
  const Eigen::ArrayXd lambda = es.eigenvalues().array();
  const Eigen::ArrayXd s = (lambda > eigen_threshold).select(lambda, 0.0);
  const Eigen::ArrayXd s_sqrt = s.sqrt();
  const Eigen::ArrayXd s_inv_sqrt = (lambda > eigen_threshold).select(lambda.sqrt().inverse(), 0.0);
  prior.J_ = s_sqrt.matrix().asDiagonal() * es.eigenvectors().transpose();
  prior.r0_ = s_inv_sqrt.matrix().asDiagonal() * es.eigenvectors().transpose() * bk;
  prior.tangent_dim_ = layout_.nk;
  for (int k : layout_.kept) {
    prior.blocks_.push_back(layout_.order[k]);
    prior.sizes_.push_back(layout_.info[k].size);
    prior.tangent_offsets_.push_back(layout_.info[k].offset - layout_.nd - layout_.ne);
    prior.x0_.push_back(Eigen::Map<const Eigen::VectorXd>(layout_.order[k], layout_.info[k].size));
  }
  return prior;
}

MarginalizationPrior Marginalizer::marginalize(double eigen_threshold) {
  orderBlocks();
  linearise();
  Eigen::MatrixXd Hkk;
  Eigen::VectorXd bk;
  schurComplement(eigen_threshold, Hkk, bk);
  MarginalizationPrior prior = priorFrom(Hkk, bk, eigen_threshold);
  factors_.clear();
  return prior;
}

}  // namespace supervins
