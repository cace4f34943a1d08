#include "sweep/slurm.h"

#include <filesystem>
#include <sys/stat.h>

#include "core/atomic_file.h"
#include "core/strings.h"

namespace nco::sweep {

std::string shell_quote(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+@%") == std::string::npos;
  if (plain) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {

std::string command(const std::string& executable, const std::vector<std::string>& args) {
  std::string out = shell_quote(executable);
  for (const auto& a : args) out += " " + shell_quote(a);
  return out;
}

void write_script(const std::string& path, const std::string& text) {
  write_file_atomic(path, text);
  ::chmod(path.c_str(), 0755);
}

}  // namespace

SlurmScripts write_slurm_scripts(const Sweep& sweep, const std::string& out_dir, const std::string& executable,
                                 const std::vector<std::string>& sweep_args, const std::string& workdir) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  const std::string logs = fs::absolute(fs::path(workdir) / sweep.dir / "slurm").lexically_normal().string();
  fs::create_directories(logs);  // Slurm does not create the --output folder
  const Resources& r = sweep.resources;
  auto header = [&](const std::string& job, const std::string& output) {
    std::string s = "#!/bin/bash\n";
    s += "#SBATCH --job-name=" + job + "\n";
    s += "#SBATCH --cpus-per-task=" + std::to_string(r.cpus_per_task) + "\n";
    s += "#SBATCH --mem=" + r.mem + "\n";
    s += "#SBATCH --time=" + r.time + "\n";
    if (!r.partition.empty()) s += "#SBATCH --partition=" + r.partition + "\n";
    s += "#SBATCH --output=" + logs + "/" + output + "\n";
    for (const auto& e : r.extra) s += "#SBATCH " + e + "\n";
    return s;
  };
  SlurmScripts out;
  out.array = (fs::path(out_dir) / (sweep.name + ".sbatch")).string();
  out.report = (fs::path(out_dir) / (sweep.name + "-report.sbatch")).string();
  out.submit = (fs::path(out_dir) / "submit.sh").string();

  const std::size_t n = sweep.points.size();
  std::string array = header("nco-" + sweep.name, "%x-%A_%a.out");
  array.insert(array.find("#SBATCH --cpus"), "#SBATCH --array=0-" + std::to_string(n - 1) +
                                                  (r.max_parallel > 0 ? "%" + std::to_string(r.max_parallel) : "") + "\n");
  array += "# nco-sweep " + sweep.name + ": array task K runs point K (" + std::to_string(n) + " points, listed by\n";
  array += "# nco-sweep --dry-run). A task that ends early resumes where it stopped when submitted again.\n";
  array += "set -euo pipefail\ncd " + shell_quote(workdir) + "\n";
  std::vector<std::string> point_args = sweep_args;
  array += "exec " + command(executable, point_args) + " --point \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"\n";
  write_script(out.array, array);

  std::string report = header("nco-" + sweep.name + "-report", "%x-%j.out");
  report.replace(report.find("--cpus-per-task=" + std::to_string(r.cpus_per_task)), ("--cpus-per-task=" + std::to_string(r.cpus_per_task)).size(),
                 "--cpus-per-task=1");
  report += "# Gathers the points' results into the sweep's report (results.csv, table.md, ...).\n";
  report += "set -euo pipefail\ncd " + shell_quote(workdir) + "\n";
  std::vector<std::string> report_args = sweep_args;
  report_args.push_back("--report");
  report += "exec " + command(executable, report_args) + "\n";
  write_script(out.report, report);

  std::string submit = "#!/bin/bash\n# Submits the point array, then the report once every array task has ended.\nset -euo pipefail\n";
  submit += "job=$(sbatch --parsable " + shell_quote(fs::absolute(out.array).string()) + ")\n";
  submit += "sbatch --dependency=afterany:\"${job%%;*}\" " + shell_quote(fs::absolute(out.report).string()) + "\n";
  submit += "echo \"submitted array job ${job%%;*} (" + std::to_string(n) + " points) and its report\"\n";
  write_script(out.submit, submit);
  return out;
}

}  // namespace nco::sweep
