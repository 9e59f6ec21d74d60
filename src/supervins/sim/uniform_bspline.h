#pragma once
// Uniform B-spline bases in matrix form (Qin, "General matrix representations for B-splines",
// 2000). On segment i with local time u in [0, 1) a spline of order N (degree N - 1) is
//   x(u) = sum_j B_j(u) c_{i+j},  B_j(u) = sum_n M(n, j) u^n,
// and the cumulative form used on Lie groups sums the basis from the right:
//   B~_j(u) = sum_{l >= j} B_l(u).
// Derivatives with respect to u come from differentiating the power vector, so values and
// derivatives of any order are exact.

#include <Eigen/Core>

namespace supervins::sim {

namespace detail {

constexpr double binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double result = 1.0;
  for (int i = 1; i <= k; ++i) result = result * (n - k + i) / i;
  return result;
}

constexpr double factorial(int n) {
  double result = 1.0;
  for (int i = 2; i <= n; ++i) result *= i;
  return result;
}

constexpr double integerPower(double base, int exponent) {
  double result = 1.0;
  for (int i = 0; i < exponent; ++i) result *= base;
  return result;
}

}  // namespace detail

/// M(n, j): coefficient of u^n in the basis function of control point j.
template <int N>
Eigen::Matrix<double, N, N> uniformBlendingMatrix() {
  static_assert(N >= 2 && N <= 8, "supported orders: 2..8");
  Eigen::Matrix<double, N, N> m;
  constexpr int k = N;
  for (int n = 0; n < k; ++n) {
    for (int j = 0; j < k; ++j) {
      double sum = 0.0;
      for (int s = j; s < k; ++s) {
        const double sign = ((s - j) % 2 == 0) ? 1.0 : -1.0;
        sum += sign * detail::binomial(k, s - j) * detail::integerPower(k - s - 1, k - 1 - n);
      }
      m(n, j) = detail::binomial(k - 1, n) * sum / detail::factorial(k - 1);
    }
  }
  return m;
}

/// M~(n, j) = sum_{l >= j} M(n, l); column 0 is (1, 0, ..., 0) (the basis sums to one).
template <int N>
Eigen::Matrix<double, N, N> cumulativeBlendingMatrix() {
  const Eigen::Matrix<double, N, N> m = uniformBlendingMatrix<N>();
  Eigen::Matrix<double, N, N> c = m;
  for (int j = N - 2; j >= 0; --j) c.col(j) += c.col(j + 1);
  return c;
}

/// d^derivative/du^derivative of (1, u, u^2, ..., u^{N-1}).
template <int N>
Eigen::Matrix<double, N, 1> powerVector(double u, int derivative) {
  Eigen::Matrix<double, N, 1> p = Eigen::Matrix<double, N, 1>::Zero();
  for (int n = derivative; n < N; ++n) {
    double coefficient = 1.0;
    for (int d = 0; d < derivative; ++d) coefficient *= (n - d);
    p[n] = coefficient * detail::integerPower(u, n - derivative);
  }
  return p;
}

}  // namespace supervins::sim
