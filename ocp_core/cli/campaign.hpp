// `ocp campaign FILE`: a matrix of runs of one deployment (seeds x variants of --set), run in
// parallel as `ocp launch` processes, judged by criteria over the evaluators' summaries
// (docs/evaluation.md). The file format, the criteria and the output directory are described
// there.
#pragma once

#include <ocp/error.hpp>

#include <string>
#include <vector>

namespace ocp::campaign {

/// `<instance>.<measure> <op> <number or instance.measure>`.
struct Criterion {
  std::string text;
  SourceLoc loc;
  std::string lhs;           // instance.measure
  std::string op;            // > >= < <= == !=
  std::string rhs_measure;   // instance.measure, or "" for a number
  double rhs_value = 0.0;
};

struct Variant {
  std::string name;
  std::vector<std::string> sets;
};

struct Campaign {
  std::string name;
  std::string file;          // the campaign file
  std::string deployment;    // resolved against the campaign file's directory
  std::vector<std::string> sets;  // for every run
  bool single_process = true;
  int domain = 100;          // runs use domain, domain + 1, ... (one per parallel slot)
  std::vector<long long> seeds;
  std::vector<Variant> variants;  // at least one ("default", no sets)
  std::vector<Criterion> criteria;
};

/// Reads and checks a campaign file; every problem in `d` (file:line:column), nothing thrown
/// for bad content.
Campaign load(const std::string& path, Diagnostics& d);

struct Options {
  int jobs = 0;              // 0: the processors this process may run on
  std::string out;           // "" : <name>.campaign in the working directory
  std::string ocp_exe;       // the ocp executable to launch runs with
  bool rerun = false;        // run finished runs again
};

/// Runs what is not finished yet, then writes results.csv and results.md and prints the table.
/// Returns the exit status: 0 every criterion held in every run, 1 otherwise.
int run(const Campaign& c, const Options& o);

}  // namespace ocp::campaign
