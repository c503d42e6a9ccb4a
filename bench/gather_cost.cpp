// bench/gather_cost.cpp — what one AVX-512 gather costs on this CPU, in cycles per instruction:
// four independent gathers per iteration from a table in L1/L2 (so the numbers are throughput,
// not a latency chain), 20 M iterations, for the gather forms the CPU ray caster can use: 16
// dwords with 32-bit indices (vpgatherdd), 8 qwords with 32-bit indices (vpgatherdq), 8 qwords
// with 64-bit indices (vpgatherqq), 8 dwords with 64-bit indices (vpgatherqd), and a 16-dword
// gather with half and with none of its lanes enabled. bench/gather_cost.sh builds and runs it
// (docs/BENCHMARKS.md, docs/RENDERING.md "What bounds it").
#include <immintrin.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

std::vector<uint32_t> gTable(1 << 16);

template <class F>
void measure(const char* name, double ghz, F step) {
    constexpr int kIterations = 20000000;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kIterations; ++i) step(i);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double ns = s / kIterations / 4 * 1e9;
    std::printf("| %s | %.2f | %.1f |\n", name, ns, ns * ghz);
}

}  // namespace

int main(int argc, char** argv) {
    const double ghz = argc > 1 ? std::atof(argv[1]) : 2.1;
    for (size_t i = 0; i < gTable.size(); ++i) gTable[i] = uint32_t(i * 2654435761u);
    const int* base = reinterpret_cast<const int*>(gTable.data());
    // Lanes 37 entries apart: every lane reads its own cache line.
    const __m512i idx =
        _mm512_mullo_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                           _mm512_set1_epi32(37));
    const __m256i idx8 = _mm512_castsi512_si256(idx);
    const __m512i idx64 = _mm512_cvtepi32_epi64(idx8);
    __m512i a0 = idx, a1 = idx, a2 = idx, a3 = idx;
    // Every gather merges into a zeroed register: a gather's destination is also its input, and
    // with a constant all-on mask the compiler drops the source and reuses one register for all
    // four, chaining them into one latency chain. A zero it cannot see through and masks known
    // only at run time keep the four apart.
    __m512i zero;
    asm("vpxord %0, %0, %0" : "=v"(zero));
    const __m256i zero8 = _mm512_castsi512_si256(zero);
    const __mmask16 on16 = __mmask16(argc > 2 ? std::atoi(argv[2]) : 0xffff);
    const __mmask8 on8 = __mmask8(on16);
    std::printf("| gather | ns per gather | cycles at %.1f GHz |\n| --- | ---: | ---: |\n", ghz);
    // Four gathers a round, at offsets 0, 64, 128 and 192 entries from a moving start.
    auto four = [&](const char* name, auto gather) {
        measure(name, ghz, [&](int i) {
            const int start = i & 4095;
            a0 = _mm512_xor_si512(a0, gather(start));
            a1 = _mm512_xor_si512(a1, gather(start + 64));
            a2 = _mm512_xor_si512(a2, gather(start + 128));
            a3 = _mm512_xor_si512(a3, gather(start + 192));
        });
    };
    for (auto [name, lanes] : {std::pair{"vpgatherdd, 16 x 32 bit", on16},
                               std::pair{"vpgatherdd, 8 of 16 lanes on", __mmask16(on16 & 0x5555)},
                               std::pair{"vpgatherdd, no lane on", __mmask16(on16 & 0)}})
        four(name, [&, lanes](int at) {
            return _mm512_mask_i32gather_epi32(
                zero, lanes, _mm512_add_epi32(idx, _mm512_set1_epi32(at)), base, 4);
        });
    four("vpgatherdq, 8 x 64 bit, 32-bit indices", [&](int at) {
        return _mm512_mask_i32gather_epi64(zero, on8, _mm256_add_epi32(idx8, _mm256_set1_epi32(at)),
                                           base, 8);
    });
    four("vpgatherqq, 8 x 64 bit, 64-bit indices", [&](int at) {
        return _mm512_mask_i64gather_epi64(zero, on8,
                                           _mm512_add_epi64(idx64, _mm512_set1_epi64(at)), base, 8);
    });
    four("vpgatherqd, 8 x 32 bit, 64-bit indices", [&](int at) {
        return _mm512_castsi256_si512(_mm512_mask_i64gather_epi32(
            zero8, on8, _mm512_add_epi64(idx64, _mm512_set1_epi64(at)), base, 4));
    });
    // Keep the results alive.
    const __m512i all = _mm512_xor_si512(_mm512_xor_si512(a0, a1), _mm512_xor_si512(a2, a3));
    std::fprintf(stderr, "(checksum %d)\n", _mm512_reduce_add_epi32(all));
}
