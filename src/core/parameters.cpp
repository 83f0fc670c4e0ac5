#include "parameters.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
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

Parameter& ParameterList::pushNumber(const std::string& name, Parameter::Field field, std::string description,
                                     double min, double max) {
  Parameter& p = push(name, field, std::move(description));
  p.min = min;
  p.max = max;
  return p;
}

Parameter& ParameterList::add(const std::string& name, double& field, std::string description, double min,
                              double max) {
  return pushNumber(name, &field, std::move(description), min, max);
}

Parameter& ParameterList::add(const std::string& name, double& field, std::string description) {
  return add(name, field, std::move(description), -HUGE_VAL, HUGE_VAL);
}

Parameter& ParameterList::add(const std::string& name, int& field, std::string description, int min,
                              int max) {
  return pushNumber(name, &field, std::move(description), min, max);
}

namespace {

constexpr double kLargestExactWhole = 9007199254740992.0;  // 2^53

}  // namespace

Parameter& ParameterList::add(const std::string& name, unsigned long& field, std::string description,
                              unsigned long long min, unsigned long long max) {
  return pushNumber(name, &field, std::move(description), double(min), double(max));
}

Parameter& ParameterList::add(const std::string& name, unsigned long long& field, std::string description,
                              unsigned long long min, unsigned long long max) {
  return pushNumber(name, &field, std::move(description), double(min), double(max));
}

Parameter& ParameterList::add(const std::string& name, unsigned long& field, std::string description) {
  Parameter& p = add(name, field, std::move(description), 0, 0);
  p.max = kLargestExactWhole;
  p.wholeTomlRange = true;
  return p;
}

Parameter& ParameterList::add(const std::string& name, unsigned long long& field, std::string description) {
  Parameter& p = add(name, field, std::move(description), 0, 0);
  p.max = kLargestExactWhole;
  p.wholeTomlRange = true;
  return p;
}

Parameter& ParameterList::addFlag(const std::string& name, bool& field, std::string description) {
  return push(name, &field, std::move(description));
}

Parameter& ParameterList::addNegatableFlag(const std::string& name, bool& field, std::string description) {
  Parameter& p = addFlag(name, field, std::move(description));
  p.negatable = true;
  return p;
}

Parameter& ParameterList::addChoice(const std::string& name, int& field, std::string description,
                                    std::vector<int> choices) {
  Parameter& p = push(name, &field, std::move(description));
  p.min = *std::min_element(choices.begin(), choices.end());
  p.max = *std::max_element(choices.begin(), choices.end());
  for (int c : choices) p.choices.push_back(std::to_string(c));
  return p;
}

Parameter& ParameterList::addText(const std::string& name, std::string& field, std::string description) {
  return push(name, &field, std::move(description));
}

Parameter& ParameterList::addCharacter(const std::string& name, char& field, std::string description) {
  return push(name, &field, std::move(description));
}

Parameter& ParameterList::addNames(const std::string& name, std::vector<std::string>& field,
                                   std::string description) {
  return push(name, &field, std::move(description));
}

Parameter& ParameterList::addChoices(const std::string& name, std::vector<std::string>& field,
                                     std::string description, std::vector<std::string> choices) {
  Parameter& p = push(name, &field, std::move(description));
  p.choices = std::move(choices);
  return p;
}

Parameter& ParameterList::addChoice(const std::string& name, std::string& field, std::string description,
                                    std::vector<std::string> choices) {
  Parameter& p = push(name, &field, std::move(description));
  p.choices = std::move(choices);
  return p;
}

Parameter& ParameterList::addChoice(const std::string& name, ChoiceAccess access, std::string description,
                                    std::vector<std::string> choices) {
  Parameter& p = push(name, std::move(access), std::move(description));
  p.choices = std::move(choices);
  return p;
}

Parameter& ParameterList::add(const std::string& name, std::vector<double>& field, std::string description,
                              double min, double max) {
  return pushNumber(name, &field, std::move(description), min, max);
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

// The bounds as written (1, 0.001, 100000000), not rounded to six digits or in exponent form.
std::string rangeText(const Parameter& p) {
  auto number = [](double v) {
    if (!std::isfinite(v)) return std::string(v < 0 ? "-inf" : "inf");
    char text[400];  // the longest fixed form of a double
    const auto end = std::to_chars(text, text + sizeof text, v, std::chars_format::fixed).ptr;
    return std::string(text, end);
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

// A list's items: an array's, each also split at commas (a list given as "x,y,z", as on the command line).
std::vector<std::string> listItems(const ConfigValue& value) {
  std::vector<std::string> items;
  for (const std::string& item : value.items)
    for (std::size_t start = 0;;) {
      const std::size_t comma = item.find(',', start);
      items.push_back(item.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  return items;
}

void checkChoice(const Parameter& p, const std::string& text, const std::string& where) {
  if (!p.choices.empty() && std::find(p.choices.begin(), p.choices.end(), text) == p.choices.end())
    throw UsageError(where + "'" + text + "' is not one of its choices");
}

}  // namespace

void ParameterList::set(const std::string& name, const ConfigValue& value, const std::string& origin) const {
  const Parameter* p = find(name);
  if (!p) throw UsageError(origin + ": unknown key '" + name + "'");
  const std::string where = origin + ": key '" + name + "': ";
  if (auto* list = std::get_if<std::vector<double>*>(&p->field)) {
    std::vector<double> values;
    for (const std::string& item : listItems(value)) values.push_back(numberValue(*p, item, false, where));
    if (values.empty()) throw UsageError(where + "takes at least one value");
    **list = std::move(values);
  } else if (auto* texts = std::get_if<std::vector<std::string>*>(&p->field)) {
    std::vector<std::string> items = listItems(value);
    for (const std::string& item : items) checkChoice(*p, item, where);
    if (items.empty()) throw UsageError(where + "takes at least one value");
    **texts = std::move(items);
  } else {
    if (value.isArray || value.items.size() != 1) throw UsageError(where + "takes one value, not a list");
    setScalar(*p, value.items.front(), where);
  }
  if (p->onSet) p->onSet();
}

void ParameterList::setScalar(const Parameter& p, const std::string& text, const std::string& where) {
  std::visit(
      [&](auto& field) {
        using F = std::decay_t<decltype(field)>;
        if constexpr (std::is_same_v<F, ChoiceAccess>) {
          checkChoice(p, text, where);
          field.set(text);
        } else if constexpr (!std::is_same_v<F, std::vector<double>*> &&
                             !std::is_same_v<F, std::vector<std::string>*>) {
          using T = std::remove_pointer_t<F>;
          if constexpr (std::is_same_v<T, bool>) {
            *field = flagValue(text, where);
          } else if constexpr (std::is_same_v<T, char>) {
            if (text.size() != 1) throw UsageError(where + "'" + text + "' is not one character");
            *field = text[0];
          } else if constexpr (std::is_same_v<T, std::string>) {
            checkChoice(p, text, where);
            *field = text;
          } else {
            *field = T(numberValue(p, text, std::is_integral_v<T>, where));
            checkChoice(p, text, where);
          }
        }
      },
      p.field);
}

namespace {

template <class T>
std::string shortestText(T value) {
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return std::string(text, end);
}

}  // namespace

std::string currentValue(const Parameter& parameter) {
  return std::visit(
      [](const auto& field) -> std::string {
        using F = std::decay_t<decltype(field)>;
        if constexpr (std::is_same_v<F, ChoiceAccess>) {
          return field.get();
        } else if constexpr (std::is_same_v<F, bool*>) {
          return *field ? "true" : "false";
        } else if constexpr (std::is_same_v<F, std::string*>) {
          return *field;
        } else if constexpr (std::is_same_v<F, char*>) {
          return std::string(1, *field);
        } else if constexpr (std::is_same_v<F, std::vector<double>*>) {
          std::string text;
          for (double v : *field) text += (text.empty() ? "" : ",") + shortestText(v);
          return text;
        } else if constexpr (std::is_same_v<F, std::vector<std::string>*>) {
          std::string text;
          for (const std::string& v : *field) text += (text.empty() ? "" : ",") + v;
          return text;
        } else {
          return shortestText(*field);
        }
      },
      parameter.field);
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
