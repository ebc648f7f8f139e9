#include <flextune/data/merge.hpp>

#include <flextune/data/shard.hpp>
#include <flextune/io/atomic_file.hpp>
#include <flextune/io/json_file.hpp>

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

namespace flextune::data {

void MergeOptions::validate() const {
  if (parts.empty()) throw std::invalid_argument("merge: no parts given (at least one)");
  if (out.empty()) throw std::invalid_argument("merge: out: empty file name");
}

namespace {

struct Part {
  std::filesystem::path path;
  Shard shard;
  Dataset data;
  std::string name() const { return path.string() + " (shard " + shard.text() + ")"; }
};

nlohmann::json recipe_of(const nlohmann::json& provenance) {
  nlohmann::json r = provenance;
  r.erase("shard");
  return r;
}

Part load_part(const std::filesystem::path& path) {
  const auto meta = sidecar_path(path);
  if (!std::filesystem::exists(meta)) {
    throw std::invalid_argument(
        path.string() + ": not a part of a sharded run: it has no sidecar " + meta.string());
  }
  Part p{path, {}, load_dataset(path)};
  if (!p.data.provenance.contains("shard")) {
    throw std::invalid_argument(path.string() +
                                ": not a part of a sharded run: its sidecar records no 'shard' "
                                "(it was made without --shard)");
  }
  if (!p.data.provenance.contains("n") || !p.data.provenance["n"].is_number_integer() ||
      p.data.provenance["n"].get<std::int64_t>() <= 0) {
    throw std::invalid_argument(meta.string() + ": a part's sidecar needs 'n', the design's size");
  }
  p.shard = shard_of(p.data.provenance, meta.string());
  const std::size_t n = p.data.provenance["n"].get<std::size_t>();
  const std::size_t first = p.shard.first(n), end = p.shard.end(n);
  for (std::size_t r = 0; r < p.data.size(); ++r) {
    const std::int64_t i = p.data.index[r];
    if (i < static_cast<std::int64_t>(first) || i >= static_cast<std::int64_t>(end)) {
      throw std::invalid_argument(p.name() + ": line " + std::to_string(r + 2) + ": index " +
                                  std::to_string(i) + " is outside the shard (indices " +
                                  std::to_string(first) + " to " + std::to_string(end - 1) + ")");
    }
  }
  // load_dataset refused duplicate indices, so the count says whether all are there.
  if (p.data.size() != end - first) {
    throw std::invalid_argument(p.name() + ": incomplete: " + std::to_string(p.data.size()) +
                                " of its " + std::to_string(end - first) +
                                " rows (rerun its dataset command, which resumes it)");
  }
  return p;
}

// Names the first key whose value differs between two recipes.
void check_same_recipe(const Part& a, const Part& b) {
  const nlohmann::json ra = recipe_of(a.data.provenance), rb = recipe_of(b.data.provenance);
  if (ra == rb) return;
  std::vector<std::string> keys;
  for (const auto& [k, v] : ra.items()) keys.push_back(k);
  for (const auto& [k, v] : rb.items()) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  for (const std::string& k : keys) {
    const nlohmann::json va = ra.contains(k) ? ra[k] : nlohmann::json();
    const nlohmann::json vb = rb.contains(k) ? rb[k] : nlohmann::json();
    if (va != vb) {
      throw std::invalid_argument(b.name() + ": another recipe than " + a.name() + ": '" + k +
                                  "' is " + vb.dump() + " there but " + va.dump() +
                                  " in the first part (the parts of one run share one recipe)");
    }
  }
}

}  // namespace

Dataset merge_shards(const std::vector<std::filesystem::path>& paths) {
  if (paths.empty()) throw std::invalid_argument("merge: no parts given (at least one)");
  std::vector<Part> parts;
  parts.reserve(paths.size());
  for (const auto& path : paths) parts.push_back(load_part(path));
  const Part& first = parts.front();
  std::map<std::size_t, const Part*> by_index;
  for (const Part& p : parts) {
    if (p.shard.count != first.shard.count) {
      throw std::invalid_argument(p.name() + ": a part of " + std::to_string(p.shard.count) +
                                  " but " + first.name() + " is a part of " +
                                  std::to_string(first.shard.count) +
                                  " (the parts of one run share one count)");
    }
    check_same_recipe(first, p);
    const auto [it, inserted] = by_index.emplace(p.shard.index, &p);
    if (!inserted) {
      throw std::invalid_argument(p.name() + ": overlaps " + it->second->name() +
                                  ": the same part twice (each part once)");
    }
  }
  std::vector<std::string> missing;
  for (std::size_t i = 1; i <= first.shard.count; ++i) {
    if (!by_index.count(i)) missing.push_back(Shard{i, first.shard.count}.text());
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw std::invalid_argument("merge: shard " + list + " missing: the parts must be 1 to " +
                                std::to_string(first.shard.count) + ", each once (" +
                                std::to_string(parts.size()) + " given)");
  }

  // The parts in shard order hold the indices in order (contiguous blocks).
  Dataset whole;
  whole.domain = first.data.domain;
  whole.provenance = recipe_of(first.data.provenance);
  whole.metric_names = first.data.metric_names;
  whole.metric_values.assign(whole.metric_names.size(), {});
  for (const auto& [i, part] : by_index) {
    const Dataset& d = part->data;
    if (d.metric_names != whole.metric_names) {
      throw std::invalid_argument(part->name() + ": other metric columns than " + first.name());
    }
    std::vector<std::size_t> order(d.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return d.index[a] < d.index[b]; });
    for (std::size_t r : order) {
      whole.inputs.push_back(d.inputs[r]);
      whole.criterion.push_back(d.criterion[r]);
      whole.stable.push_back(d.stable[r]);
      whole.index.push_back(d.index[r]);
      whole.reason.push_back(d.reason[r]);
      for (std::size_t m = 0; m < d.metric_values.size(); ++m) {
        whole.metric_values[m].push_back(d.metric_values[m][r]);
      }
    }
  }
  return whole;
}

MergeSummary merge(const MergeOptions& o) {
  o.validate();
  std::vector<io::PathOption> inputs;
  for (const auto& p : o.parts) {
    inputs.push_back({"part", p});
    inputs.push_back({"part's sidecar", sidecar_path(p)});
  }
  io::check_outputs({{"--out", o.out}, {"--out's sidecar", sidecar_path(o.out)}}, inputs);
  Dataset whole = merge_shards(o.parts);
  if (std::filesystem::exists(o.out)) {
    // A rerun of the same merge may replace its own result, nothing else.
    const auto meta = sidecar_path(o.out);
    if (!std::filesystem::exists(meta) ||
        upgraded_provenance(io::read_json_file(meta)) != whole.provenance) {
      throw std::invalid_argument(o.out.string() +
                                  " exists and is not this merge's result (no sidecar, or "
                                  "another recipe): refusing to overwrite it (delete it or "
                                  "choose another --out)");
    }
  }
  whole.source = o.out.string();
  save_dataset(whole, o.out);
  MergeSummary s;
  s.parts = o.parts.size();
  s.rows = whole.size();
  s.unstable = whole.unstable_count();  // failed rows are not unstable
  return s;
}

}  // namespace flextune::data
