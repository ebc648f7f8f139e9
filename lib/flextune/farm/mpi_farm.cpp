#include <flextune/farm/mpi_detail.hpp>
#include <flextune/farm/mpi_farm.hpp>

#include <mpi.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace flextune::farm {

using detail::check;
using detail::Outgoing;
using detail::receive;
using detail::thread_cpu_s;
using detail::wait_for_message;

namespace {

enum Tag : int { kChunk = 1, kResults = 2, kStop = 3 };

// Messages are byte buffers: numbers in the machine's representation (every rank of one
// job runs the same binary), strings with their length first.
class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  explicit Reader(const std::vector<char>& b) : bytes_(b) {}
  template <class T>
  T get() {
    if (at_ + sizeof(T) > bytes_.size()) throw std::runtime_error("MPI farm: truncated message");
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    if (at_ + n > bytes_.size()) throw std::runtime_error("MPI farm: truncated message");
    std::string s(bytes_.data() + at_, n);
    at_ += n;
    return s;
  }

 private:
  const std::vector<char>& bytes_;
  std::size_t at_ = 0;
};

void send(const std::vector<char>& bytes, int to, int tag) {
  check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD),
        "MPI_Send");
}

}  // namespace

bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv) {
  int provided = 0;
  check(MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error(
        "MPI: the library does not provide MPI_THREAD_SERIALIZED (rank 0 calls MPI from the "
        "farm's thread)");
  }
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
}

std::vector<int> MpiSession::ranks_differing_from_rank0(const std::string& value) const {
  // Rank 0's value to every rank, in pieces of at most INT_MAX bytes (MPI counts are int).
  auto length = static_cast<unsigned long long>(value.size());
  check(MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
  std::string first = rank_ == 0 ? value : std::string(static_cast<std::size_t>(length), '\0');
  constexpr std::size_t kPiece = std::numeric_limits<int>::max();
  for (std::size_t at = 0; at < first.size(); at += kPiece) {
    const auto count = static_cast<int>(std::min(kPiece, first.size() - at));
    check(MPI_Bcast(first.data() + at, count, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
  }
  const int differs = first != value ? 1 : 0;
  std::vector<int> all(static_cast<std::size_t>(size_), 0);
  check(MPI_Allgather(&differs, 1, MPI_INT, all.data(), 1, MPI_INT, MPI_COMM_WORLD),
        "MPI_Allgather");
  std::vector<int> ranks;
  for (int r = 0; r < size_; ++r) {
    if (all[static_cast<std::size_t>(r)] != 0) ranks.push_back(r);
  }
  return ranks;
}

MpiSession::~MpiSession() {
  MPI_Finalize();
}

MpiFarm::MpiFarm() {
  int size = 1;
  check(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
  if (size < 2) throw std::invalid_argument("MPI farm: needs at least 2 ranks, got 1");
  workers_ = static_cast<std::size_t>(size - 1);
}

MpiFarm::~MpiFarm() {
  try {
    finish();
  } catch (...) {
    // MPI_Finalize (or the launcher) ends the job; a destructor must not throw.
  }
}

void MpiFarm::finish() {
  if (finished_) return;
  finished_ = true;
  for (std::size_t w = 1; w <= workers_; ++w) send({}, static_cast<int>(w), kStop);
}

std::size_t chunk_bound(double chunk_s, double seconds_per_pattern, std::size_t fallback) {
  if (!(seconds_per_pattern > 0)) return fallback;
  const double n = std::ceil(chunk_s / seconds_per_pattern);
  return static_cast<std::size_t>(std::clamp(n, 1.0, 1e7));
}

namespace {

// How long rank 0 may sleep between polls: a quarter of the work of the smallest chunk a
// worker is evaluating (its oldest), between 1 and 10 ms. A result then waits at most a
// quarter of a chunk, while the worker, which holds its next chunk, goes on; and rank 0
// wakes up far less often than every 1 ms (each wake-up, MPI_Iprobe and a sleep, cost it
// 10–50 µs of CPU on this loaded VM: at 1 ms pauses more than the messages themselves).
// A chunk a worker holds, with its message, which has certainly arrived once its results
// come back.
struct Flight {
  std::vector<std::size_t> indices;
  std::unique_ptr<Outgoing> message;
};

template <class Flights>
std::chrono::microseconds poll_pause(const Flights& in_flight, double wall_s,
                                     std::size_t patterns) {
  if (patterns == 0) return std::chrono::microseconds(1000);
  std::size_t smallest = 0;
  for (const auto& w : in_flight) {
    if (!w.empty() && (smallest == 0 || w.front().indices.size() < smallest)) {
      smallest = w.front().indices.size();
    }
  }
  const double us = 0.25e6 * static_cast<double>(smallest) * wall_s / static_cast<double>(patterns);
  return std::chrono::microseconds(static_cast<long>(std::clamp(us, 1000.0, 10000.0)));
}

// Names the first key whose value differs between rank 0's evaluation provenance and a
// worker's (both data::evaluation_provenance dumps).
std::string recipe_difference(const std::string& rank0_text, const std::string& own_text) {
  const nlohmann::json rank0 = nlohmann::json::parse(rank0_text);
  const nlohmann::json own = nlohmann::json::parse(own_text);
  for (const auto& [key, value] : rank0.items()) {
    const nlohmann::json mine = own.contains(key) ? own[key] : nlohmann::json();
    if (mine != value) {
      return "its options differ from rank 0's: '" + key + "' is " + mine.dump() +
             " on this rank but " + value.dump() +
             " on rank 0 (a plant file that differs between nodes, or another flextune "
             "build?)";
    }
  }
  return "its options differ from rank 0's";
}

}  // namespace

void MpiFarm::serve(data::ChunkQueue& queue, const data::GenerateOptions& options) {
  using clock = std::chrono::steady_clock;
  // With every chunk: the workers evaluate with their own options (parsed from the same
  // command line, but a plant file is read on each node), so each checks them.
  const std::string recipe = data::evaluation_provenance(options).dump();
  const auto serve_start = clock::now();
  const double cpu_start = thread_cpu_s();
  double waiting_cpu_s = 0;
  // in_flight[w]: the chunks rank w holds, oldest (the one it evaluates) first, each with
  // its message, which has certainly arrived once its results come back.
  std::vector<std::deque<Flight>> in_flight(workers_ + 1);
  std::size_t busy = 0;
  // The oracle's wall time per pattern as the workers measure it (0 until the first results).
  double evaluated_wall_s = 0;
  std::size_t evaluated_patterns = 0;
  const auto hand_out = [&](std::size_t w) {
    const double per_pattern_s =
        evaluated_patterns ? evaluated_wall_s / static_cast<double>(evaluated_patterns) : 0.0;
    const std::size_t lo = std::max(kMinChunk, chunk_bound(kMinChunk_s, per_pattern_s, kMinChunk));
    const std::size_t hi = std::max(lo, chunk_bound(kMaxChunk_s, per_pattern_s, kMaxChunk));
    const std::size_t size = std::min(hi, data::guided_chunk_size(queue.remaining(), ranks(), lo));
    std::vector<std::size_t> chunk = queue.take(size);
    if (chunk.empty()) return;
    Writer m;
    m.put_string(recipe);
    m.put<std::uint64_t>(chunk.size());
    for (std::size_t i : chunk) {
      m.put<std::uint64_t>(i);
      const std::vector<double>& x = queue.point(i);
      m.put<std::uint64_t>(x.size());
      for (double v : x) m.put(v);
    }
    Flight f{std::move(chunk), std::make_unique<Outgoing>()};
    f.message->start(std::move(m.bytes), static_cast<int>(w), kChunk);
    ++busy;
    ++stats_.chunks;
    stats_.patterns += f.indices.size();
    in_flight[w].push_back(std::move(f));
  };
  // kChunksAhead chunks per worker: the next one is there when a chunk is done, so a
  // worker never waits for rank 0's answer (its poll, the message's way).
  for (std::size_t k = 0; k < kChunksAhead; ++k) {
    for (std::size_t w = 1; w <= workers_; ++w) hand_out(w);
  }
  std::string failure;
  while (busy > 0) {
    const double wait_start = thread_cpu_s();
    const MPI_Status status = wait_for_message(
        MPI_ANY_SOURCE, poll_pause(in_flight, evaluated_wall_s, evaluated_patterns));
    waiting_cpu_s += thread_cpu_s() - wait_start;
    const auto w = static_cast<std::size_t>(status.MPI_SOURCE);
    const std::vector<char> bytes = receive(status);
    if (w == 0 || w > workers_ || in_flight[w].empty()) {
      throw std::runtime_error("MPI farm: unexpected message from rank " + std::to_string(w));
    }
    Reader r(bytes);
    if (status.MPI_TAG != kResults) {
      throw std::runtime_error("MPI farm: unexpected message tag " +
                               std::to_string(status.MPI_TAG) + " from rank " + std::to_string(w));
    }
    // Messages between two ranks arrive in order: these are the oldest chunk's results.
    Flight done = std::move(in_flight[w].front());
    in_flight[w].pop_front();
    done.message->complete();
    // The rows of the chunk before any failure, the wall time they took, then the failure
    // ("" for none).
    const auto count = r.get<std::uint64_t>();
    if (count > done.indices.size()) {
      throw std::runtime_error("MPI farm: rank " + std::to_string(w) + " sent " +
                               std::to_string(count) + " results for a chunk of " +
                               std::to_string(done.indices.size()));
    }
    std::vector<data::PatternResult> results(count);
    for (data::PatternResult& p : results) {
      const auto state = r.get<std::uint8_t>();  // 0 unstable, 1 stable, 2 failed
      p.stable = state == 1;
      p.failed = state == 2;
      p.criterion = r.get<double>();
      p.reason = r.get_string();
      p.metrics.resize(r.get<std::uint64_t>());
      for (double& v : p.metrics) v = r.get<double>();
    }
    const double chunk_wall_s = r.get<double>();
    if (count > 0 && chunk_wall_s > 0) {
      evaluated_wall_s += chunk_wall_s;
      evaluated_patterns += count;
    }
    queue.deliver(done.indices, std::move(results), w);
    const std::string error = r.get_string();
    if (!error.empty() && failure.empty()) {
      failure = "rank " + std::to_string(w) + ": " + error;
    } else if (error.empty() && count != done.indices.size()) {
      throw std::runtime_error("MPI farm: rank " + std::to_string(w) + " sent " +
                               std::to_string(count) + " results for a chunk of " +
                               std::to_string(done.indices.size()));
    }
    --busy;
    // After a failure the chunks in flight are collected (their rows are kept), no more
    // are handed out.
    if (failure.empty()) hand_out(w);
  }
  const double wall_s = std::chrono::duration<double>(clock::now() - serve_start).count();
  const double cpu_s = thread_cpu_s() - cpu_start;
  stats_.serve_wall_s += wall_s;
  stats_.scheduling_cpu_s += cpu_s - waiting_cpu_s;
  stats_.polling_cpu_s += waiting_cpu_s;
  if (!failure.empty()) throw std::runtime_error("MPI farm: " + failure);
}

std::size_t serve_worker(const data::GenerateOptions& options, const std::string& options_error,
                         const data::ChunkEvaluator& evaluator, WorkerStats* stats) {
  std::size_t evaluated = 0;
  const double cpu_start = thread_cpu_s();
  double evaluating_s = 0;
  double waiting_s = 0;
  Outgoing reply;  // the last results, on their way while the next chunk is evaluated
  const std::string own_recipe =
      options_error.empty() ? data::evaluation_provenance(options).dump() : std::string();
  while (true) {
    const double wait_start = thread_cpu_s();
    const MPI_Status status = wait_for_message(0);
    waiting_s += thread_cpu_s() - wait_start;
    const std::vector<char> bytes = receive(status);
    if (status.MPI_TAG == kStop) {
      reply.complete();
      if (stats) {
        stats->patterns = evaluated;
        stats->evaluating_cpu_s = evaluating_s;
        stats->messaging_cpu_s = thread_cpu_s() - cpu_start - evaluating_s;
        stats->waiting_cpu_s = waiting_s;
      }
      return evaluated;
    }
    Writer answer;
    std::vector<data::PatternResult> results;
    double chunk_wall_s = 0;
    std::string error = options_error;
    try {
      if (status.MPI_TAG != kChunk) {
        throw std::runtime_error("unexpected message tag " + std::to_string(status.MPI_TAG));
      }
      Reader r(bytes);
      const std::string rank0_recipe = r.get_string();
      if (error.empty() && rank0_recipe != own_recipe) {
        error = recipe_difference(rank0_recipe, own_recipe);
      }
      const auto count = r.get<std::uint64_t>();
      std::vector<std::vector<double>> points(count);
      for (auto& x : points) {
        (void)r.get<std::uint64_t>();  // the index: rank 0 keeps track of it
        x.resize(r.get<std::uint64_t>());
        for (double& v : x) v = r.get<double>();
      }
      if (error.empty()) {
        std::exception_ptr failure;
        const double t0 = thread_cpu_s();
        const auto wall0 = std::chrono::steady_clock::now();
        results = data::evaluate_keeping_rows(options, evaluator, points, &failure);
        // Wall time sizes the chunks: what a worker's share of the run takes (an oracle
        // that waits, on I/O or another process, costs little CPU but as much time).
        chunk_wall_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        evaluating_s += thread_cpu_s() - t0;
        if (failure) std::rethrow_exception(failure);
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
    answer.put<std::uint64_t>(results.size());
    for (const data::PatternResult& p : results) {
      answer.put<std::uint8_t>(p.failed ? 2 : p.stable ? 1 : 0);
      answer.put(p.criterion);
      answer.put_string(p.reason);
      answer.put<std::uint64_t>(p.metrics.size());
      for (double v : p.metrics) answer.put(v);
    }
    answer.put(chunk_wall_s);
    answer.put_string(error);
    evaluated += results.size();
    reply.start(std::move(answer.bytes), 0, kResults);
  }
}

}  // namespace flextune::farm
