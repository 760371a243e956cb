#pragma once
// A scene table's keys, declared once (scene_keys.cpp has the lists): the reader reads the
// plain ones from the list, meta.json writes them from it, and the key tables of
// docs/scene-format.md are generated from it (`tofsim keys TABLE --markdown`, sync-tested).
// Keys with more structure (resolution, the optics group, poses, lists, tables) are read and
// written by hand; their rows here carry the docs only.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tof/scene/scene_desc.h"
#include "toml_reader.h"

namespace tof {

// meta.json: always, only when it differs from the default (keys added later, so that older
// scenes keep their meta.json bytes), or by hand (it is written with others). An optional
// number (absent: the key's own meaning, e.g. an isotropic light, or a default that depends on
// other keys) is written only when given.
enum class KeyMeta { always, when_not_default, by_hand };

// A word key stored as an enum (scene_desc.h's EnumWords): the member as its index into the
// enum's words, so that one KeyDecl alternative serves every enum.
template <class Desc>
struct EnumMember {
  int (*get)(const Desc&) = nullptr;
  void (*read)(TableReader&, const std::string& key, Desc&) = nullptr;  // TableReader::word
  std::vector<std::string> words;                                       // in the enum's order
};
template <class T>
struct MemberOf;
template <class D, class E>
struct MemberOf<E D::*> {
  using Desc = D;
  using Type = E;
};
// `.member = enum_member<&SensorDesc::correlation>()`: the key's words are the enum's.
template <auto Member>
EnumMember<typename MemberOf<decltype(Member)>::Desc> enum_member() {
  using Desc = typename MemberOf<decltype(Member)>::Desc;
  using E = typename MemberOf<decltype(Member)>::Type;
  EnumMember<Desc> m;
  m.get = [](const Desc& d) { return int(d.*Member); };
  m.read = [](TableReader& r, const std::string& key, Desc& d) { d.*Member = r.word(key, d.*Member); };
  for (const char* w : EnumWords<E>::names) m.words.push_back(w);
  return m;
}

template <class Desc>
struct KeyDecl {
  // The docs' row: the key (or keys read together), unit, default, accepted values, meaning.
  std::string key;
  std::string unit;
  std::string default_text;
  std::string range_text;
  std::string meaning;
  // A plain key: the member it sets, and its check (a number's range, an integer's bounds, a
  // word's choices). monostate: read and written by hand.
  std::variant<std::monostate, double Desc::*, std::optional<double> Desc::*, Vec3d Desc::*, int Desc::*,
               std::optional<int> Desc::*, bool Desc::*, std::string Desc::*, EnumMember<Desc>>
      member;
  Range range;
  int integer_min = 0, integer_max = 0;
  std::vector<std::string> words;
  KeyMeta meta = KeyMeta::always;

  bool plain() const { return member.index() != 0; }
  // Whether the row documents `name` (a row may name several keys: "`fx`, `fy`").
  bool documents(const std::string& name) const { return key.find("`" + name + "`") != std::string::npos; }
  // The key's name, for a row that names one key ("`fov_deg`" -> "fov_deg").
  std::string name() const {
    return key.size() > 2 && key.front() == '`' && key.back() == '`' ? key.substr(1, key.size() - 2) : key;
  }
};

const std::vector<KeyDecl<SensorDesc>>& sensor_keys();
const std::vector<KeyDecl<SamplingDesc>>& sampling_keys();
const std::vector<KeyDecl<SequenceDesc>>& sequence_keys();
const std::vector<KeyDecl<TransientDesc>>& transient_keys();
// The tables with poses and keyframes: their poses, keys, shapes and models are read by hand
// (structure everywhere), their plain keys from these lists.
const std::vector<KeyDecl<CameraDesc>>& camera_keys();
const std::vector<KeyDecl<LightDesc>>& light_keys();
const std::vector<KeyDecl<ObjectDesc>>& object_keys();
const std::vector<KeyDecl<ExposureDesc>>& exposure_keys();

// Reads the plain keys of `keys` present in `r` over the values already in `desc`.
template <class Desc>
void read_plain_keys(TableReader& r, Desc& desc, const std::vector<KeyDecl<Desc>>& keys) {
  for (const KeyDecl<Desc>& k : keys) {
    const std::string name = k.name();
    std::visit(
        [&](auto member) {
          using Member = decltype(member);
          if constexpr (std::is_same_v<Member, double Desc::*>)
            desc.*member = r.number(name, desc.*member, k.range);
          else if constexpr (std::is_same_v<Member, std::optional<double> Desc::*>) {
            if (auto v = r.optional_number(name, k.range)) desc.*member = v;
          } else if constexpr (std::is_same_v<Member, Vec3d Desc::*>) {  // [x, y, z], each in the range
            if (auto v = r.optional_numbers(name, 3, k.range)) desc.*member = {(*v)[0], (*v)[1], (*v)[2]};
          } else if constexpr (std::is_same_v<Member, int Desc::*>) {
            desc.*member = static_cast<int>(r.integer(name, desc.*member, k.integer_min, k.integer_max));
          } else if constexpr (std::is_same_v<Member, std::optional<int> Desc::*>) {
            if (r.has(name))
              desc.*member = static_cast<int>(r.integer(name, k.integer_min, k.integer_min, k.integer_max));
          } else if constexpr (std::is_same_v<Member, bool Desc::*>)
            desc.*member = r.boolean(name, desc.*member);
          else if constexpr (std::is_same_v<Member, std::string Desc::*>)
            desc.*member = r.string(name, desc.*member, k.words);
          else if constexpr (std::is_same_v<Member, EnumMember<Desc>>)
            member.read(r, name, desc);
        },
        k.member);
  }
}

// Writes the plain keys of `desc` into `out` as `keys` say (meta.json).
template <class Desc>
void write_plain_keys(const Desc& desc, nlohmann::json& out, const std::vector<KeyDecl<Desc>>& keys) {
  static const Desc defaults{};
  for (const KeyDecl<Desc>& k : keys) {
    if (k.meta == KeyMeta::by_hand) continue;
    const std::string name = k.name();
    std::visit(
        [&](const auto& member) {
          using Member = std::decay_t<decltype(member)>;
          if constexpr (std::is_same_v<Member, EnumMember<Desc>>) {
            if (k.meta == KeyMeta::always || member.get(desc) != member.get(defaults))
              out[name] = member.words[size_t(member.get(desc))];
          } else if constexpr (std::is_same_v<Member, std::optional<double> Desc::*> ||
                               std::is_same_v<Member, std::optional<int> Desc::*>) {
            if (desc.*member) out[name] = *(desc.*member);
          } else if constexpr (!std::is_same_v<Member, std::monostate>) {
            if (k.meta == KeyMeta::always || desc.*member != defaults.*member) out[name] = desc.*member;
          }
        },
        k.member);
  }
}

}  // namespace tof
