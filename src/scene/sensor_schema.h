#pragma once
// The [sensor] table's keys, declared once: the reader reads the plain ones from this list,
// meta.json writes them from it, and the key table of docs/scene-format.md is generated from
// it (`tofsim keys --markdown`, sync-tested). Keys with more structure (resolution, the optics
// group, lists, tables) are read and written by hand; their rows here carry the docs only.
#include <string>
#include <variant>
#include <vector>

#include "tof/scene/scene_desc.h"
#include "toml_reader.h"

namespace tof {

struct SensorKey {
  // The docs' row: the key (or keys read together), unit, default, accepted values, meaning.
  std::string key;
  std::string unit;
  std::string default_text;
  std::string range_text;
  std::string meaning;
  // A plain key: the member it sets, and its check (a number's range, an integer's bounds, a
  // word's choices). monostate: read and written by hand.
  std::variant<std::monostate, double SensorDesc::*, int SensorDesc::*, bool SensorDesc::*, std::string SensorDesc::*>
      member;
  Range range;
  int integer_min = 0, integer_max = 0;
  std::vector<std::string> words;
  // meta.json: always, only when it differs from the default (keys added later, so that older
  // scenes keep their meta.json bytes), or by hand (it is written with others).
  enum class Meta { always, when_not_default, by_hand } meta = Meta::always;

  bool plain() const { return member.index() != 0; }
  // The key's name for a plain key (its row names one key).
  std::string name() const;
};

const std::vector<SensorKey>& sensor_keys();

// Reads the plain keys present in `r` over the values already in `s`.
void read_plain_sensor_keys(TableReader& r, SensorDesc& s);

}  // namespace tof
