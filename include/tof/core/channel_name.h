#pragma once
// Channel names become file names (distance_000000.npy) and EXR layer names: a fixed character
// set, so that no name can carry a path ("../x", "/tmp/x") or a character a file system or a
// format treats specially.
#include <string>

namespace tof {

// A letter or '_' first, then letters, digits and '_'; 1 to 64 characters. A stage's declared
// per-exposure channels may end in "<i>" (tap_a_<i>), which stands for the exposure's index.
bool is_channel_name(const std::string& name);

// What is wrong with a name that is_channel_name refuses, for an error message.
std::string channel_name_problem(const std::string& name);

}  // namespace tof
