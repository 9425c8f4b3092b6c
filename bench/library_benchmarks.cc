// Well-kept libraries against the hand-written kernels (issue 19, docs/performance.md "Libraries
// against the hand-written kernels"), each on the avx512 and avx2 targets, 4096 values per run:
//   log:      SLEEF Sleef_logd{8,4}_u10 / _u35 against the generator's logarithm (detail::Log
//             vectorised, common/random_kernels.cc);
//   sin/cos:  SLEEF Sleef_sincospid{8,4}_u35 of 2 pi k / 2^53 against the generator's exact
//             quarter-turn reduction and Taylor polynomials (BoxMuller's angle);
//   words:    Random123 Philox4x32-10 (two 64-bit words per counter) against the SplitMix64
//             counter words (RandomStream::NextU64 vectorised).
// Run: build/bench/wcs_library_benchmarks (targets this CPU lacks are skipped).

#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "bench/library_kernels.h"
#include "common/random_kernels.h"
#include "wcs/common/random.h"
#include "wcs/common/simd.h"

namespace {

namespace lib = wcs::bench::library;
namespace own = wcs::random::kernels;
using wcs::simd::Target;

constexpr int kN = 4096;

struct Data {
  std::vector<double> u, out, out2;
  std::vector<std::uint64_t> words;
  Data() : u(kN), out(kN), out2(kN), words(kN) {
    wcs::random::RandomStream rs(1, wcs::random::Purpose::kTest, 0, 0);
    for (int i = 0; i < kN; ++i) {
      words[i] = rs.NextU64();
      u[i] = (static_cast<double>(words[i] >> 11) + 0.5) * 0x1.0p-53;
    }
  }
};

bool Runs(benchmark::State& state, Target t) {
  if (static_cast<int>(t) <= static_cast<int>(wcs::simd::Best())) return true;
  state.SkipWithError("this CPU does not run the target");
  return false;
}

Target TargetOf(const benchmark::State& state) { return state.range(0) == 1 ? Target::kAvx512 : Target::kAvx2; }

void Finish(benchmark::State& state) {
  state.SetLabel(wcs::simd::Name(TargetOf(state)));
  state.SetItemsProcessed(state.iterations() * kN);
}

void BM_LogHandWritten(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  for (auto _ : state) {
    (wide ? own::avx512::Logs : own::avx2::Logs)(d.u.data(), d.out.data(), kN);
    benchmark::DoNotOptimize(d.out.data());
  }
  Finish(state);
}

void BM_LogSleefU10(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  for (auto _ : state) {
    (wide ? lib::avx512::SleefLogs : lib::avx2::SleefLogs)(d.u.data(), d.out.data(), kN, true);
    benchmark::DoNotOptimize(d.out.data());
  }
  Finish(state);
}

void BM_LogSleefU35(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  for (auto _ : state) {
    (wide ? lib::avx512::SleefLogs : lib::avx2::SleefLogs)(d.u.data(), d.out.data(), kN, false);
    benchmark::DoNotOptimize(d.out.data());
  }
  Finish(state);
}

void BM_SinCosHandWritten(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  for (auto _ : state) {
    (wide ? own::avx512::UnitCircle : own::avx2::UnitCircle)(d.words.data(), d.out.data(), d.out2.data(), kN);
    benchmark::DoNotOptimize(d.out.data());
  }
  Finish(state);
}

void BM_SinCosSleefU35(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  for (auto _ : state) {
    (wide ? lib::avx512::SleefUnitCircle : lib::avx2::SleefUnitCircle)(d.words.data(), d.out.data(), d.out2.data(), kN);
    benchmark::DoNotOptimize(d.out.data());
  }
  Finish(state);
}

void BM_WordsSplitMix64(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  std::uint64_t counter = 7;
  for (auto _ : state) {
    (wide ? own::avx512::NextWords : own::avx2::NextWords)(counter++, d.words.data(), kN);
    benchmark::DoNotOptimize(d.words.data());
  }
  Finish(state);
}

void BM_WordsPhilox4x32(benchmark::State& state) {
  if (!Runs(state, TargetOf(state))) return;
  Data d;
  const bool wide = TargetOf(state) == Target::kAvx512;
  std::uint64_t counter = 7;
  for (auto _ : state) {
    (wide ? lib::avx512::PhiloxWords : lib::avx2::PhiloxWords)(0x1234567ULL, counter++, d.words.data(), kN);
    benchmark::DoNotOptimize(d.words.data());
  }
  Finish(state);
}

// Arg 1 = avx512, 0 = avx2, side by side.
BENCHMARK(BM_LogHandWritten)->Arg(1)->Arg(0);
BENCHMARK(BM_LogSleefU10)->Arg(1)->Arg(0);
BENCHMARK(BM_LogSleefU35)->Arg(1)->Arg(0);
BENCHMARK(BM_SinCosHandWritten)->Arg(1)->Arg(0);
BENCHMARK(BM_SinCosSleefU35)->Arg(1)->Arg(0);
BENCHMARK(BM_WordsSplitMix64)->Arg(1)->Arg(0);
BENCHMARK(BM_WordsPhilox4x32)->Arg(1)->Arg(0);

}  // namespace

BENCHMARK_MAIN();
