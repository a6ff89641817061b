#pragma once
// Ensembling: the heatmaps of several models averaged into one before sampling.
#include <vector>

#include "gohome/heatmap.hpp"

namespace gohome {

// Weighted average of heatmaps with identical geometry (how the paper ensembles models). Weights are
// normalised to sum 1. Throws InputError on mismatched geometry or non-positive total weight.
void ensemble_heatmaps(const std::vector<const Heatmap*>& maps, const std::vector<double>& weights,
                       Heatmap& out);

}  // namespace gohome
