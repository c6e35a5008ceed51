// Helpers shared by the servo tests: matching synthetic observations by id.
#pragma once

#include <vector>

#include "siftservo/servo/moments.hpp"
#include "siftservo/synth/planar_scene.hpp"

namespace siftservo::test {

/// Matches (reference index, current index) of the features seen in both observations.
inline std::vector<servo::Match> match_by_id(const synth::Observation& reference, const synth::Observation& current) {
  std::vector<servo::Match> matches;
  for (std::size_t i = 0; i < reference.ids.size(); ++i)
    for (std::size_t j = 0; j < current.ids.size(); ++j)
      if (reference.ids[i] == current.ids[j]) matches.push_back({static_cast<int>(i), static_cast<int>(j), 0.0F});
  return matches;
}

}  // namespace siftservo::test
