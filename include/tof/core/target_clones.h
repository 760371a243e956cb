#pragma once
// Hot loops are compiled for AVX-512, AVX2 and a baseline, picked at load time (an ifunc).
// ThreadSanitizer builds leave that out: the ifunc resolver runs during relocation, before
// the sanitizer's runtime is initialised, and crashes there.
#ifdef TOF_NO_TARGET_CLONES
#define TOF_TARGET_CLONES
#else
#define TOF_TARGET_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
