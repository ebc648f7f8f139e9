#include <flextune/archive/bytes.hpp>
#include <flextune/archive/run_result.hpp>
#include <flextune/data/farm.hpp>
#include <flextune/farm/mpi_detail.hpp>
#include <flextune/farm/mpi_farm.hpp>
#include <flextune/farm/mpi_run_farm.hpp>

#include <chrono>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string_view>

namespace flextune::farm {

namespace {

// Tags of their own: a data set's farm (tags 1–3) and this one never serve one command,
// but a message of one must never be read as the other's.
enum Tag : int { kRunChunk = 11, kRunResults = 12, kRunStop = 13 };

std::vector<char> to_message(std::string bytes) {
  return std::vector<char>(bytes.begin(), bytes.end());
}

// A chunk: its keys (exact bytes) and each one's wall-clock limit, which the key leaves out.
std::vector<char> chunk_message(const std::vector<const archive::RunKey*>& keys) {
  archive::ByteWriter w;
  w.u64(keys.size());
  for (const archive::RunKey* k : keys) {
    w.text(k->bytes());
    w.f64(k->options.wall_time_limit_s);
  }
  return to_message(std::move(w.bytes()));
}

// One answer per key: 1 and the result (its bytes, then whether the run failed, which the
// archive's codec does not keep: failed runs are never archived), or 0 and the error.
struct Answer {
  sim::SimulationResult result;
  std::string error;
};

std::vector<Answer> evaluate(const std::vector<archive::RunKey>& keys) {
  std::vector<Answer> out(keys.size());
  try {
    std::vector<sim::SimulationResult> results = tune::run_locally(keys, 1);
    for (std::size_t i = 0; i < keys.size(); ++i) out[i].result = std::move(results[i]);
  } catch (const std::exception&) {
    // One bad key must not cost the others their runs: each alone, each with its error.
    for (std::size_t i = 0; i < keys.size(); ++i) {
      try {
        out[i].result = tune::run_locally({keys[i]}, 1).front();
      } catch (const std::exception& e) {
        out[i].error = e.what();
      }
    }
  }
  return out;
}

}  // namespace

struct MpiRunFarm::Request {
  const std::vector<archive::RunKey>* keys = nullptr;
  std::vector<sim::SimulationResult> results;
  std::size_t left = 0;
  std::string error;  ///< the first error of any of its runs
};

// A chunk a worker holds, with its message (kept alive until it has certainly arrived: its
// results come back).
struct MpiRunFarm::Chunk {
  std::vector<Item> items;
  std::unique_ptr<detail::Outgoing> message;
};

MpiRunFarm::MpiRunFarm() {
  int size = 1;
  detail::check(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
  if (size < 2) throw std::invalid_argument("MPI run farm: needs at least 2 ranks, got 1");
  workers_ = static_cast<std::size_t>(size - 1);
  runs_per_rank_.assign(workers_ + 1, 0);
  dispatcher_ = std::thread([this] { dispatch(); });
  evaluator_ = std::thread([this] { evaluate_here(); });
}

MpiRunFarm::~MpiRunFarm() {
  finish();
}

std::size_t MpiRunFarm::capacity() const {
  return kChunksAhead * ranks();
}

std::vector<std::size_t> MpiRunFarm::runs_per_rank() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return runs_per_rank_;
}

std::vector<sim::SimulationResult> MpiRunFarm::run(const std::vector<archive::RunKey>& keys) {
  for (const archive::RunKey& k : keys) {
    if (!k.archivable()) {
      throw std::invalid_argument("MPI run farm: a run that records a trajectory has no key");
    }
  }
  if (keys.empty()) return {};
  Request request;
  request.keys = &keys;
  request.results.resize(keys.size());
  request.left = keys.size();
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopping_) throw std::runtime_error("MPI run farm: already finished");
  for (std::size_t i = 0; i < keys.size(); ++i) queue_.push_back({&request, i});
  work_.notify_all();
  done_.wait(lock, [&] { return request.left == 0; });
  if (!request.error.empty()) throw std::runtime_error("MPI run farm: " + request.error);
  return std::move(request.results);
}

bool MpiRunFarm::lone_run_locked() const {
  return queue_.size() == 1 && chunks_out_ == 0;
}

std::vector<MpiRunFarm::Item> MpiRunFarm::take_locked(std::size_t evaluators) {
  const double per_run_s =
      evaluated_runs_ ? evaluated_wall_s_ / static_cast<double>(evaluated_runs_) : 0.0;
  // A batch too small for chunks of the data set farm's least size (a learning loop's q
  // points, a robust candidate's samples) is spread over the ranks instead: the runs'
  // wall time, not the messages', then decides.
  const std::size_t share = (queue_.size() + evaluators - 1) / evaluators;
  const std::size_t lo =
      std::min(std::max(kMinChunk, chunk_bound(kMinChunk_s, per_run_s, kMinChunk)),
               std::max<std::size_t>(1, share));
  const std::size_t hi = std::max(lo, chunk_bound(kMaxChunk_s, per_run_s, kMaxChunk));
  const std::size_t size = std::min(hi, data::guided_chunk_size(queue_.size(), evaluators, lo));
  std::vector<Item> items(queue_.begin(), queue_.begin() + static_cast<long>(size));
  queue_.erase(queue_.begin(), queue_.begin() + static_cast<long>(size));
  return items;
}

void MpiRunFarm::evaluate_here() {
  while (true) {
    std::vector<Item> items;
    std::vector<archive::RunKey> keys;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Workers first: rank 0 takes a chunk only while every worker holds its
      // kChunksAhead, so a remote rank never idles for want of work rank 0 kept; but a
      // lone run with nothing in flight (a sequential strategy's) is rank 0's, which
      // spares it the round trip (a worker's poll: about 3 ms a run on a loaded machine).
      evaluator_idle_ = true;
      work_.wait(lock, [&] {
        return (!queue_.empty() && (workers_full_ || lone_run_locked())) || stopping_;
      });
      evaluator_idle_ = false;
      if (queue_.empty()) return;
      items = take_locked(ranks());
      for (const Item& it : items) keys.push_back((*it.request->keys)[it.index]);
    }
    const auto start = std::chrono::steady_clock::now();
    std::vector<Answer> answers = evaluate(keys);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::lock_guard<std::mutex> lock(mutex_);
    evaluated_wall_s_ += wall_s;
    evaluated_runs_ += items.size();
    runs_per_rank_[0] += items.size();
    for (std::size_t k = 0; k < items.size(); ++k) {
      Request& r = *items[k].request;
      if (!answers[k].error.empty() && r.error.empty()) r.error = "rank 0: " + answers[k].error;
      r.results[items[k].index] = std::move(answers[k].result);
      --r.left;
    }
    done_.notify_all();
  }
}

void MpiRunFarm::dispatch() {
  std::vector<std::deque<Chunk>> in_flight(workers_ + 1);
  std::size_t busy = 0;
  std::chrono::microseconds pause(20);
  const auto fail_all = [&](const std::string& why) {
    // Every run queued or in flight gets the error; the caller throws it.
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    const auto fail = [&](const Item& it) {
      if (it.request->error.empty()) it.request->error = why;
      --it.request->left;
    };
    for (const Item& it : queue_) fail(it);
    queue_.clear();
    for (auto& w : in_flight) {
      for (Chunk& c : w) {
        for (const Item& it : c.items) fail(it);
      }
      w.clear();
    }
    done_.notify_all();
    work_.notify_all();
  };
  try {
    while (true) {
      // Hand out, one chunk per worker per round, up to kChunksAhead each.
      for (std::size_t round = 0; round < kChunksAhead; ++round) {
        for (std::size_t w = 1; w <= workers_; ++w) {
          if (in_flight[w].size() > round) continue;
          Chunk chunk;
          std::vector<const archive::RunKey*> keys;
          {
            const std::lock_guard<std::mutex> lock(mutex_);
            if (queue_.empty() || (evaluator_idle_ && lone_run_locked())) break;
            chunk.items = take_locked(ranks());
            ++chunks_out_;
          }
          // The requests stay alive while their runs are not delivered: no lock needed.
          for (const Item& it : chunk.items) keys.push_back(&(*it.request->keys)[it.index]);
          chunk.message = std::make_unique<detail::Outgoing>();
          chunk.message->start(chunk_message(keys), static_cast<int>(w), kRunChunk);
          in_flight[w].push_back(std::move(chunk));
          ++busy;
        }
      }
      bool full = true;
      for (std::size_t w = 1; w <= workers_; ++w)
        full = full && in_flight[w].size() == kChunksAhead;
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (full && !workers_full_) work_.notify_all();
        workers_full_ = full;
      }
      if (busy == 0) {
        std::unique_lock<std::mutex> lock(mutex_);
        // Until there is work for the workers (a lone run is left to rank 0's evaluator).
        work_.wait(lock, [&] {
          return (!queue_.empty() && !(evaluator_idle_ && lone_run_locked())) || stopping_;
        });
        if (queue_.empty() && stopping_) break;  // nothing left
        continue;
      }
      int flag = 0;
      MPI_Status status;
      detail::check(MPI_Iprobe(MPI_ANY_SOURCE, kRunResults, MPI_COMM_WORLD, &flag, &status),
                    "MPI_Iprobe");
      if (!flag) {
        // Short sleeps, doubling while nothing comes (a blocking receive spins a core away
        // from rank 0's own evaluator); new queued work wakes it at once.
        std::unique_lock<std::mutex> lock(mutex_);
        work_.wait_for(lock, pause, [&] { return !queue_.empty(); });
        pause = std::min(pause * 2, std::chrono::microseconds(1000));
        continue;
      }
      pause = std::chrono::microseconds(20);
      const auto w = static_cast<std::size_t>(status.MPI_SOURCE);
      const std::vector<char> bytes = detail::receive(status);
      if (w == 0 || w > workers_ || in_flight[w].empty()) {
        throw std::runtime_error("unexpected results from rank " + std::to_string(w));
      }
      // Messages between two ranks arrive in order: the oldest chunk's results.
      Chunk done = std::move(in_flight[w].front());
      in_flight[w].pop_front();
      --busy;
      done.message->complete();
      archive::ByteReader r(std::string_view(bytes.data(), bytes.size()));
      if (r.u8() != 1) throw std::runtime_error("rank " + std::to_string(w) + ": " + r.text());
      const std::uint64_t count = r.u64();
      if (count != done.items.size()) {
        throw std::runtime_error("rank " + std::to_string(w) + " answered " +
                                 std::to_string(count) + " runs of a chunk of " +
                                 std::to_string(done.items.size()));
      }
      std::vector<Answer> answers(count);
      for (Answer& a : answers) {
        if (r.u8() == 1) {
          a.result = archive::result_from_bytes(r.text());
          a.result.failed = r.u8() == 1;
        } else {
          a.error = r.text();
        }
      }
      const double wall_s = r.f64();
      const std::lock_guard<std::mutex> lock(mutex_);
      --chunks_out_;
      evaluated_wall_s_ += wall_s;
      evaluated_runs_ += count;
      runs_per_rank_[w] += count;
      for (std::size_t k = 0; k < count; ++k) {
        Request& req = *done.items[k].request;
        if (!answers[k].error.empty() && req.error.empty()) {
          req.error = "rank " + std::to_string(w) + ": " + answers[k].error;
        }
        req.results[done.items[k].index] = std::move(answers[k].result);
        --req.left;
      }
      done_.notify_all();
    }
  } catch (const std::exception& e) {
    // MPI itself failed (or a worker broke the protocol): the job cannot go on; every
    // caller gets the error (the command fails), and the workers are told to stop below
    // so that MPI_Finalize does not wait for them.
    fail_all(std::string("the farm failed: ") + e.what());
  }
  for (std::size_t w = 1; w <= workers_; ++w) {
    // Best effort after a failure: a worker that is gone cannot be told.
    (void)MPI_Send(nullptr, 0, MPI_BYTE, static_cast<int>(w), kRunStop, MPI_COMM_WORLD);
  }
}

void MpiRunFarm::finish() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    stopping_ = true;
  }
  work_.notify_all();
  if (dispatcher_.joinable()) dispatcher_.join();
  if (evaluator_.joinable()) evaluator_.join();
}

std::size_t serve_run_worker() {
  std::size_t evaluated = 0;
  detail::Outgoing reply;  // the last results, on their way while the next chunk runs
  while (true) {
    const MPI_Status status = detail::wait_for_message(0);
    const std::vector<char> bytes = detail::receive(status);
    if (status.MPI_TAG == kRunStop) {
      reply.complete();
      return evaluated;
    }
    archive::ByteWriter answer;
    std::vector<archive::RunKey> keys;
    std::string error;
    try {
      if (status.MPI_TAG != kRunChunk) {
        throw std::runtime_error("unexpected message tag " + std::to_string(status.MPI_TAG));
      }
      archive::ByteReader r(std::string_view(bytes.data(), bytes.size()));
      const std::uint64_t count = r.u64();
      if (count > bytes.size()) throw std::runtime_error("a chunk of " + std::to_string(count));
      keys.reserve(count);
      for (std::uint64_t i = 0; i < count; ++i) {
        keys.push_back(archive::RunKey::from_bytes(r.text()));
        keys.back().options.wall_time_limit_s = r.f64();
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
    const auto start = std::chrono::steady_clock::now();
    const std::vector<Answer> answers = evaluate(keys);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // A chunk that cannot be read (a protocol fault: every rank runs one binary) is
    // answered with the error alone; rank 0 then fails the job's runs with it.
    answer.u8(error.empty() ? 1 : 0);
    if (!error.empty()) answer.text(error);
    if (error.empty()) answer.u64(answers.size());
    for (const Answer& a : answers) {
      if (a.error.empty()) {
        answer.u8(1);
        answer.text(archive::result_bytes(a.result));
        answer.u8(a.result.failed ? 1 : 0);
      } else {
        answer.u8(0);
        answer.text(a.error);
      }
    }
    if (error.empty()) answer.f64(wall_s);
    evaluated += answers.size();
    reply.start(to_message(std::move(answer.bytes())), 0, kRunResults);
  }
}

}  // namespace flextune::farm
