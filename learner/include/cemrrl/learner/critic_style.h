// How a robot's twin-Q critic is built (SacOptions::critic_style, NetworkConfig).
#pragma once

namespace cemrrl::learner {

// How the twin Q is built. The paper (docs/behaviour.md §5.1): one trunk with two output
// heads, no normalisation. Ours (docs/behaviour.md §8.4): two independent networks, as in SAC
// and TD3, so that min(Q1, Q2) compares two estimates whose errors are not shared; and
// LayerNorm before each hidden activation, which keeps the critic's features bounded while
// its targets grow.
struct CriticStyle {
  bool separate_twins = false;
  bool layer_norm = false;
};

}  // namespace cemrrl::learner
