#include "parameters.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <type_traits>

#include "errors.h"

namespace sieve {

Parameter& ParameterList::push(const std::string& name, Parameter::Field field, std::string description) {
  Parameter p;
  p.name = prefix_ + name;
  p.description = std::move(description);
  p.group = group_;
  p.field = field;
  parameters_.push_back(std::move(p));
  return parameters_.back();
}

Parameter& ParameterList::add(const std::string& name, double& field, std::string description, double min,
                              double max) {
  Parameter& p = push(name, &field, std::move(description));
  p.min = min;
  p.max = max;
  return p;
}

Parameter& ParameterList::add(const std::string& name, double& field, std::string description) {
  return add(name, field, std::move(description), -HUGE_VAL, HUGE_VAL);
}

Parameter& ParameterList::add(const std::string& name, int& field, std::string description, int min,
                              int max) {
  Parameter& p = push(name, &field, std::move(description));
  p.min = min;
  p.max = max;
  return p;
}

Parameter& ParameterList::add(const std::string& name, std::size_t& field, std::string description, int min,
                              int max) {
  Parameter& p = push(name, &field, std::move(description));
  p.min = min;
  p.max = max;
  return p;
}

Parameter& ParameterList::addFlag(const std::string& name, bool& field, std::string description) {
  return push(name, &field, std::move(description));
}

Parameter& ParameterList::addChoice(const std::string& name, std::string& field, std::string description,
                                    std::vector<std::string> choices) {
  Parameter& p = push(name, &field, std::move(description));
  p.choices = std::move(choices);
  return p;
}

void ParameterList::inheritGroundTable() {
  for (Parameter& p : parameters_) p.fromGroundTable = true;
}

void ParameterList::append(const ParameterList& other) {
  for (Parameter p : other.parameters_) {
    if (p.group.empty()) p.group = group_;
    parameters_.push_back(std::move(p));
  }
}

const Parameter* ParameterList::find(const std::string& name) const {
  for (const Parameter& p : parameters_)
    if (p.name == name) return &p;
  return nullptr;
}

namespace {

// A number as TOML prints it, the whole text taken (no trailing characters), finite.
bool parseNumber(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(out);
}

std::string rangeText(const Parameter& p) {
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return std::string(text);
  };
  return "[" + number(p.min) + ", " + number(p.max) + "]";
}

// The value of a number parameter, checked against its range (and whole for integer fields).
double numberValue(const Parameter& p, const std::string& text, bool whole, const std::string& where) {
  double v = 0;
  if (!parseNumber(text, v)) throw UsageError(where + "'" + text + "' is not a number");
  if (whole && v != std::floor(v)) throw UsageError(where + "'" + text + "' is not a whole number");
  if (!(v >= p.min && v <= p.max)) throw UsageError(where + text + " is outside " + rangeText(p));
  return v;
}

bool flagValue(const std::string& text, const std::string& where) {
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  throw UsageError(where + "'" + text + "' is not true or false");
}

}  // namespace

void ParameterList::set(const std::string& name, const ConfigValue& value, const std::string& origin) const {
  const Parameter* p = find(name);
  if (!p) throw UsageError(origin + ": unknown key '" + name + "'");
  const std::string where = origin + ": key '" + name + "': ";
  if (value.isArray || value.items.size() != 1) throw UsageError(where + "takes one value, not a list");
  const std::string& text = value.items.front();
  std::visit(
      [&](auto* field) {
        using T = std::remove_pointer_t<decltype(field)>;
        if constexpr (std::is_same_v<T, bool>) {
          *field = flagValue(text, where);
        } else if constexpr (std::is_same_v<T, std::string>) {
          if (!p->choices.empty() &&
              std::find(p->choices.begin(), p->choices.end(), text) == p->choices.end())
            throw UsageError(where + "'" + text + "' is not one of its choices");
          *field = text;
        } else {
          *field = T(numberValue(*p, text, std::is_integral_v<T>, where));
        }
      },
      p->field);
  if (p->onSet) p->onSet();
}

void configureParameters(const ParameterList& parameters, const std::string& commandPath,
                         const SensorModel* preset, const ConfigFile* config,
                         const std::vector<std::string>& alreadySet) {
  std::set<std::string> done(alreadySet.begin(), alreadySet.end());
  auto apply = [&](const std::string& key, const ConfigValue& value, const std::string& origin) {
    if (parameters.find(key) && done.insert(key).second) parameters.set(key, value, origin);
  };
  if (config) {
    auto table = config->tables.find(commandPath);
    if (table != config->tables.end())
      for (const auto& [key, value] : table->second) apply(key, value, config->path);
    for (const auto& [key, value] : config->topLevel) apply(key, value, config->path);
  }
  if (!preset) return;
  auto fromGround = [&](const std::string& key) {
    const Parameter* p = parameters.find(key);
    return p && p->fromGroundTable;
  };
  for (const PresetSetting& s : presetSettings(*preset, commandPath, fromGround))
    apply(s.key, *s.value, preset->sourcePath);
}

}  // namespace sieve
