// `sieve classify` as a library call (docs/classification.md): segment sets and map folders classified
// against one template library, results.csv per input, and a map folder's classes written back in place.
#pragma once

#include <string>
#include <vector>

#include "classifier.h"

namespace sieve {

// One input of a batch (a segment set or a map folder) and its objects' classes.
struct ClassifiedInput {
  std::string input;                    // as given
  std::string name;                     // its sub-folder of the output (the input's name, made unique)
  std::string dir;                      // the segment set read (a map folder's segments/)
  bool mapFolder = false;               // a map folder (its classes can be written back), else a segment set
  std::vector<ClassObject> objects;     // with the set's labels when it has them (scored in the report)
  std::vector<std::uint32_t> segments;  // each object's segment id (labels.csv's segment column)
  std::vector<Prediction> predictions;  // one per object
  double seconds = 0;                   // s, reading and classifying it
};

// A batch classification (`sieve classify`): the library it ran against and every input's result.
struct ClassifyBatch {
  ClassifyMethod method = ClassifyMethod::TemplateIcp;
  ClassifyParams params;
  std::string templatesDir;             // the library's folder (the default library's when none was given)
  std::vector<ClassObject> templates;   // the library, prepared
  std::vector<ClassifiedInput> inputs;  // in the order given
  double templateSeconds = 0;           // reading and preparing the library
};

// Every input (segment set or map folder) against the library in templatesDir (empty: the default library).
// Throws InputError naming the input for one that is neither, and for an unusable library.
ClassifyBatch classifyBatch(const std::vector<std::string>& inputs, const std::string& templatesDir,
                            ClassifyMethod method, const ClassifyParams& params);

// results.csv rows (file,segment,predicted,score,template,overlap,method) of one input.
std::string resultsCsv(const ClassifyBatch& batch, const ClassifiedInput& input);

// Writes a map folder's classes: map.ply's classification of each classified segment's object points (the
// class code, docs/classes.md; unknown stays 1), segments.csv's class column and segments/labels.csv's, each
// file replaced by an atomic rename.
void writeMapClasses(const std::string& mapDir, const std::vector<std::uint32_t>& segments,
                     const std::vector<std::string>& classes);

// `sieve map`'s step: the map folder's segments classified against the default library (or templatesDir) and
// written back. Returns the counts per class as "N car, M pole, ...".
std::string classifyMapFolder(const std::string& mapDir, const std::string& templatesDir,
                              ClassifyMethod method, const ClassifyParams& params);

}  // namespace sieve
