// A stage's tunable values as data: each parameter's config key, help text, --help heading, the field of the
// stage's parameter struct it sets and the values it accepts. The stage lists them once
// (rangeGroundParameters, columnGroundParameters, ...); the CLI turns the list into options and a library
// caller sets them from a preset or a config file (config.h: configureParameters) without any command line.
// docs/architecture.md "Configuration".
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include "config.h"

namespace sieve {

// A choice the stage holds as something else than text (an enum): read and written through its names.
struct ChoiceAccess {
  std::function<std::string()> get;
  std::function<void(const std::string&)> set;
};

struct Parameter {
  // size_t and uint64_t fields are one of the two unsigned types on every common platform.
  using Field = std::variant<double*, int*, unsigned long*, unsigned long long*, bool*, char*, std::string*,
                             std::vector<double>*, std::vector<std::string>*, ChoiceAccess>;
  std::string name;         // config key, and the CLI flag --NAME
  std::string description;  // help text, its unit first ("m: ...")
  std::string group;        // --help heading; empty: the heading of whoever lists it
  Field field;              // where the value goes
  double min = 0, max = 0;  // numbers (each of a list): accepted values, inclusive (infinite: unbounded)
  std::vector<std::string> choices;  // text (each of a list): the accepted values
  bool negatable = false;            // a flag the command line also takes as --no-NAME
  bool wholeTomlRange = false;       // a whole number anywhere in [0, 2^53] (a seed): no range in --help
  bool fromGroundTable = false;      // a preset's [ground] value reaches `segment` and `map` too
  std::function<void()> onSet;       // after a value is set: fields tied to this one follow it
};

// The parameter's current value as a config file would hold it: numbers in their shortest exact form, a list
// comma-separated, flags true or false.
std::string currentValue(const Parameter& parameter);

class ParameterList {
 public:
  // Parameters added from here on get NAME prefixed ("map-" for the merged map's columns).
  explicit ParameterList(std::string prefix = "") : prefix_(std::move(prefix)) {}

  // Parameters added from here on go under this --help heading ("": the lister's).
  void heading(std::string group) { group_ = std::move(group); }
  // A number accepted in [min, max]; a whole number for integer fields.
  Parameter& add(const std::string& name, double& field, std::string description, double min, double max);
  // A number without bounds (a sign or a magnitude means something to the stage).
  Parameter& add(const std::string& name, double& field, std::string description);
  Parameter& add(const std::string& name, int& field, std::string description, int min, int max);
  Parameter& add(const std::string& name, unsigned long& field, std::string description,
                 unsigned long long min, unsigned long long max);
  Parameter& add(const std::string& name, unsigned long long& field, std::string description,
                 unsigned long long min, unsigned long long max);
  // A whole number from 0 to 2^53 (a seed): every value a TOML file holds exactly as a double.
  Parameter& add(const std::string& name, unsigned long long& field, std::string description);
  Parameter& add(const std::string& name, unsigned long& field, std::string description);
  Parameter& addFlag(const std::string& name, bool& field, std::string description);
  // A flag also offered as --no-NAME (one that is on by default).
  Parameter& addNegatableFlag(const std::string& name, bool& field, std::string description);
  Parameter& addChoice(const std::string& name, std::string& field, std::string description,
                       std::vector<std::string> choices);
  // A whole number that must be one of `choices`.
  Parameter& addChoice(const std::string& name, int& field, std::string description,
                       std::vector<int> choices);
  // Free text: a path, a frame range, a name.
  Parameter& addText(const std::string& name, std::string& field, std::string description);
  // One character (a delimiter).
  Parameter& addCharacter(const std::string& name, char& field, std::string description);
  // A choice held as an enum: `get` gives the current value's name, `set` takes one of `choices`.
  Parameter& addChoice(const std::string& name, ChoiceAccess access, std::string description,
                       std::vector<std::string> choices);
  // Several of `choices` (given one after another on the command line, an array in TOML).
  Parameter& addChoices(const std::string& name, std::vector<std::string>& field, std::string description,
                        std::vector<std::string> choices);
  // A list of names (comma-separated on the command line, an array in TOML).
  Parameter& addNames(const std::string& name, std::vector<std::string>& field, std::string description);
  // A list of numbers, each in [min, max] (comma-separated on the command line, an array in TOML).
  Parameter& add(const std::string& name, std::vector<double>& field, std::string description, double min,
                 double max);
  // Every parameter listed so far takes a preset's [ground] value in `segment` and `map` too (the range-image
  // ground's: both run it on a spinning sensor's scans).
  void inheritGroundTable();
  // Every parameter of `other` after these (its headings kept; ours where it has none).
  void append(const ParameterList& other);

  const std::vector<Parameter>& parameters() const { return parameters_; }
  const Parameter* find(const std::string& name) const;
  // Sets NAME from its value as a TOML file gives it (config.h). Throws UsageError "ORIGIN: key 'NAME': why"
  // for an unknown key, a value of the wrong kind or out of range.
  void set(const std::string& name, const ConfigValue& value, const std::string& origin) const;

 private:
  Parameter& push(const std::string& name, Parameter::Field field, std::string description);
  Parameter& pushNumber(const std::string& name, Parameter::Field field, std::string description, double min,
                        double max);
  static void setScalar(const Parameter& p, const std::string& text, const std::string& where);

  std::string prefix_, group_;
  std::vector<Parameter> parameters_;
};

// The library's configuration call: sets the listed parameters as `sieve COMMAND` would from a preset and a
// config file, highest first and each key once: `alreadySet` (the command line's), the config file's
// [COMMAND] table, its top-level keys, then the preset's settings for COMMAND (config.h: presetSettings).
// Keys the list does not hold are left to their owners (a config file names every command's options).
// Throws UsageError for a value of the wrong kind or out of range.
void configureParameters(const ParameterList& parameters, const std::string& commandPath,
                         const SensorModel* preset, const ConfigFile* config,
                         const std::vector<std::string>& alreadySet = {});

}  // namespace sieve
