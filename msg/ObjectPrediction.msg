# The K predicted futures of one object, by descending probability (probabilities sum to 1).
int64 id
ObjectClass classification
bool fallback            # true: physics fallback, not the network
string fallback_reason   # why, when fallback
PredictedTrajectory[] trajectories
