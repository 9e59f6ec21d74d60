#pragma once
// Marginalisation into a prior (VINS-Fusion's MarginalizationInfo, re-cut): the factors that
// touch the states leaving the window are linearised once, their Gauss-Newton system
// H dx = -b is reduced to the remaining states by the Schur complement, and the result is
// stored as a linear residual r(dx) = r0 + J dx with J^T J = H*, J^T r0 = b*, around the
// linearisation point x0, which stays fixed from then on. (The next marginalisation's factors
// are linearised at x0 too only with the estimator's `first_estimate_jacobians`.)
//
// Parameter blocks are raw pointers into the estimator's state; blocks of size 7 are poses
// (PoseManifold, tangent size 6), all others are Euclidean. Factors must follow PoseManifold's
// lifted-Jacobian convention.

#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>

namespace supervins {

/// The linear prior left by a marginalisation.
class MarginalizationPrior {
 public:
  /// A prior r(dx) = J dx on `blocks` around their current values (e.g. bias priors at
  /// initialisation); J is square, one row and column per tangent dimension of the blocks.
  static MarginalizationPrior fromJacobian(std::vector<double*> blocks, std::vector<int> sizes, Eigen::MatrixXd J);

  bool empty() const { return blocks_.empty(); }
  const std::vector<double*>& blocks() const { return blocks_; }
  const std::vector<int>& blockSizes() const { return sizes_; }
  bool contains(const double* block) const;
  int tangentDimension() const { return tangent_dim_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }
  const Eigen::VectorXd& residual0() const { return r0_; }
  /// The values of the blocks the prior was linearised at (x0), in blocks() order.
  const std::vector<Eigen::VectorXd>& linearizationPoint() const { return x0_; }
  /// Offset of block k's tangent dimensions in the rows and columns of jacobian().
  int tangentOffset(std::size_t k) const { return tangent_offsets_[k]; }
  /// The reduced information H* = J^T J and gradient b* = J^T r0 at x0.
  Eigen::MatrixXd information() const { return J_.transpose() * J_; }
  Eigen::VectorXd gradient() const { return J_.transpose() * r0_; }

  /// Points the prior at new storage for its blocks (when the window slides, the state of slot
  /// k moves to slot k - 1). `map` returns the new address of each block.
  void remapBlocks(const std::function<double*(double*)>& map);

  /// The prior's residual and tangent Jacobian (rows = tangentDimension()) at the values
  /// `values[k]` of its blocks; the pose columns include the exact d Log / d theta.
  void evaluate(double const* const* values, double* residual, double** jacobians) const;

 private:
  friend class Marginalizer;
  std::vector<double*> blocks_;
  std::vector<int> sizes_;
  std::vector<int> tangent_offsets_;
  std::vector<Eigen::VectorXd> x0_;
  int tangent_dim_ = 0;
  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
};

/// The prior as a Ceres factor over its blocks (values from the current problem).
class MarginalizationFactor final : public ceres::CostFunction {
 public:
  /// `prior` must outlive the factor.
  explicit MarginalizationFactor(const MarginalizationPrior* prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const MarginalizationPrior* prior_;
};

class Marginalizer {
 public:
  /// Starts a new marginalisation (keeps buffers).
  void clear();

  /// A factor that touches the states being marginalised. `drop` lists the indices (into
  /// `blocks`) of the blocks to marginalise; a block dropped by any factor is dropped everywhere.
  /// `loss` (may be null) is not owned and must outlive marginalize().
  void addFactor(std::unique_ptr<ceres::CostFunction> cost, const ceres::LossFunction* loss, std::vector<double*> blocks,
                 std::vector<int> drop);

  /// Linearises every factor at the current values of its blocks and returns the prior on the
  /// kept blocks. Eigenvalues of the reduced system below `eigen_threshold` are treated as
  /// zero (the pseudo-inverse VINS-Fusion uses for weakly observed directions).
  MarginalizationPrior marginalize(double eigen_threshold = 1e-8);

  /// The dense system of the last marginalize() before reduction, in its block order (dropped
  /// blocks first): for tests.
  Eigen::MatrixXd fullInformation() const { return H_storage_.topLeftCorner(full_dim_, full_dim_); }
  Eigen::VectorXd fullGradient() const { return b_storage_.head(full_dim_); }
  int droppedDimension() const { return dropped_dim_; }

 private:
  struct Factor {
    std::unique_ptr<ceres::CostFunction> cost;
    const ceres::LossFunction* loss = nullptr;
    std::vector<double*> blocks;
    std::vector<int> drop;
  };
  struct BlockInfo {
    int size = 0;
    bool dropped = false;
    bool independent_scalar = true;  // dropped, size 1 and never in a factor with another such block
    int offset = 0;                  // tangent offset in the full system
  };
  /// The blocks of the factors in system order: independent dropped scalars (nd tangent
  /// dimensions), other dropped blocks (ne), kept blocks (nk).
  struct Layout {
    std::unordered_map<double*, int> index;  // block -> position in order / info
    std::vector<double*> order;
    std::vector<BlockInfo> info;
    std::vector<int> kept;
    int nd = 0, ne = 0, nk = 0;
  };

  void orderBlocks();
  /// The full system H, b of all factors at the blocks' current values.
  void linearise();
  void addToSystem(const Factor& f);
  /// Ceres' corrector of a robust loss on the stacked Jacobian; returns the residual scaling.
  double applyLoss(const ceres::LossFunction& loss, const Eigen::Map<Eigen::VectorXd>& r);
  /// The system reduced to the kept blocks.
  void schurComplement(double eigen_threshold, Eigen::MatrixXd& Hkk, Eigen::VectorXd& bk);
  MarginalizationPrior priorFrom(const Eigen::MatrixXd& Hkk, const Eigen::VectorXd& bk, double eigen_threshold) const;

  std::vector<Factor> factors_;
  Layout layout_;
  // Buffers reused across calls (their pages stay touched).
  Eigen::MatrixXd H_storage_;
  Eigen::VectorXd b_storage_;
  int full_dim_ = 0;
  int dropped_dim_ = 0;
  std::vector<double> residual_buffer_;
  Eigen::MatrixXd stacked_, jtj_;
  Eigen::VectorXd jtr_;
  std::vector<std::vector<double>> jacobian_buffers_;
  std::vector<double*> jac_ptrs_;
  std::vector<int> block_of_;  // per block of the current factor: index into layout_.info
};

/// Tangent size of a parameter block of `size` doubles (7 = pose -> 6).
inline int tangentSizeOf(int size) { return size == 7 ? 6 : size; }

}  // namespace supervins
