#include <gtest/gtest.h>

#include "supervins/common/so3.h"

namespace supervins {
namespace {

TEST(So3, ExpLogRoundTrip) {
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(1e-9, 0, 0),
                                   Eigen::Vector3d(3.0, 0.5, -0.4), Eigen::Vector3d(0, 0, 0)}) {
    EXPECT_LT((so3::log(so3::exp(v)) - v).norm(), 1e-12) << v.transpose();
  }
}

TEST(So3, ExpMatchesAngleAxis) {
  const Eigen::Vector3d v(0.4, -0.1, 0.7);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(v.norm(), v.normalized()));
  EXPECT_LT(so3::exp(v).angularDistance(q), 1e-14);
}

TEST(So3, RightJacobianFirstOrder) {
  const Eigen::Vector3d phi(0.3, -0.5, 0.2);
  const Eigen::Vector3d d(1e-6, -2e-6, 0.5e-6);
  const Eigen::Quaterniond lhs = so3::exp(Eigen::Vector3d(phi + d));
  const Eigen::Quaterniond rhs = so3::exp(phi) * so3::exp(Eigen::Vector3d(so3::rightJacobian(phi) * d));
  EXPECT_LT(lhs.angularDistance(rhs), 1e-11);
  EXPECT_LT((so3::rightJacobian(phi) * so3::rightJacobianInverse(phi) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

}  // namespace
}  // namespace supervins
