// Job-array parts: the parts of one count cover every design index exactly once, in
// blocks whose sizes differ by at most one; "i/n" parsing and its refusals; guided chunk
// sizes (the farms' schedule) stay within their bounds and shrink towards the end.
#include <flextune/data/farm.hpp>
#include <flextune/data/shard.hpp>

#include "check.hpp"

#include <stdexcept>
#include <vector>

using namespace flextune::data;

int main() {
  // Cover: for every n and count, parts 1..count partition [0, n).
  for (std::size_t n : {1u, 2u, 7u, 30u, 2000u, 9999991u}) {
    for (std::size_t count : {1u, 2u, 3u, 7u, 64u}) {
      if (count > n) continue;
      std::size_t expected_first = 0, smallest = n, largest = 0;
      for (std::size_t i = 1; i <= count; ++i) {
        const Shard s{i, count};
        s.validate(n);
        CHECK(s.first(n) == expected_first);  // contiguous: no gap, no overlap
        const std::size_t size = s.end(n) - s.first(n);
        CHECK(size >= 1);
        smallest = std::min(smallest, size);
        largest = std::max(largest, size);
        expected_first = s.end(n);
      }
      CHECK(expected_first == n);  // the last part ends at n
      CHECK(largest - smallest <= 1);
    }
  }
  // The documented formula on one case: 10 patterns in 3 parts: [0,3) [3,6) [6,10).
  CHECK(Shard({1, 3}).end(10) == 3);
  CHECK(Shard({2, 3}).first(10) == 3 && Shard({2, 3}).end(10) == 6);
  CHECK(Shard({3, 3}).first(10) == 6 && Shard({3, 3}).end(10) == 10);

  // Parsing.
  const Shard p = Shard::parse("2/5", "--shard");
  CHECK(p.index == 2 && p.count == 5);
  CHECK(p.text() == "2/5");
  for (const char* bad : {"", "2", "/5", "2/", "a/5", "2/b", "-1/5", "+2/5", " 2/5", "2/5/1",
                          "1.5/3", "2 /5", "99999999999999999999/3"}) {
    CHECK_THROWS_WITH(Shard::parse(bad, "--shard"), "is not a part i/n");
  }
  CHECK_THROWS_WITH(Shard::parse("x", "--shard"), "--shard: 'x'");
  // Range rules, each named.
  CHECK_THROWS_WITH(Shard({3, 2}).validate(10), "shard 3/2: the part must be between 1 and 2");
  CHECK_THROWS_WITH(Shard({0, 2}).validate(10), "shard 0/2: the part must be between 1 and 2");
  CHECK_THROWS_WITH(Shard({0, 0}).validate(10), "shard 0/0: the number of parts must be >= 1");
  CHECK_THROWS_WITH(Shard({1, 11}).validate(10), "more parts than the 10 patterns");
  CHECK(Shard{}.whole());

  // Provenance round trip, and a record that does not match its n refused.
  nlohmann::json prov = {{"n", 10}, {"shard", shard_provenance({2, 3}, 10)}};
  CHECK(prov["shard"]["first_index"] == 3 && prov["shard"]["end_index"] == 6);
  const Shard back = shard_of(prov, "x.meta.json");
  CHECK(back.index == 2 && back.count == 3);
  CHECK(shard_of(nlohmann::json{{"n", 10}}, "x").whole());
  prov["shard"]["end_index"] = 7;
  CHECK_THROWS_WITH(shard_of(prov, "x.meta.json"), "records indices [3, 7)");
  prov["shard"]["index"] = "2";
  CHECK_THROWS_WITH(shard_of(prov, "x.meta.json"), "'shard' must be an object");

  // Guided chunks: ceil(remaining / (2 workers)), at least min_chunk, at most remaining.
  CHECK(guided_chunk_size(2000, 2, 4) == 500);
  CHECK(guided_chunk_size(10, 2, 4) == 4);
  CHECK(guided_chunk_size(3, 2, 4) == 3);
  CHECK(guided_chunk_size(0, 2, 4) == 0);
  CHECK(guided_chunk_size(7, 0, 0) == 4);  // 0 workers or a 0 minimum are taken as 1
  std::size_t remaining = 2000, chunks = 0, last = 2000;
  while (remaining > 0) {
    const std::size_t c = guided_chunk_size(remaining, 3, 4);
    CHECK(c >= 1 && c <= remaining && c <= last);  // never grows
    last = c;
    remaining -= c;
    ++chunks;
  }
  CHECK(chunks < 60);  // far fewer messages than patterns
  return flextune_test::report();
}
