#include "supervins/loop/bow_vector.h"

#include <algorithm>

namespace supervins::loop {

double l1Score(const BowVector& a, const BowVector& b) {
  double score = 0.0;
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->word < ib->word) {
      ++ia;
    } else if (ib->word < ia->word) {
      ++ib;
    } else {
      score += std::min(ia->weight, ib->weight);
      ++ia;
      ++ib;
    }
  }
  return score;
}

}  // namespace supervins::loop
