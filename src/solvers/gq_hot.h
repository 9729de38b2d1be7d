/*
** gq_hot.h -- GQ_HOT marks a small loop kernel that carries a solver's cost:
** GCC builds it for x86-64-v4 (AVX-512) and x86-64-v3 (AVX2) as well as the
** portable default and picks one at load time (target_clones, an ifunc).
** ISO C mode (-std=c11) keeps -ffp-contract=off, so no clone fuses a
** multiply and an add: every clone rounds exactly as the default one and the
** results do not depend on the machine. Off under AddressSanitizer (whose
** interceptors and ifunc resolvers do not mix) and for other compilers.
** No optimize("O3"): with it the ARKODE right-hand side and vector kernels
** cost about 20 % more CPU on the full sweep (measured, same results).
*/
#ifndef GQ_HOT_H
#define GQ_HOT_H

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define GQ_HOT __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define GQ_HOT
#endif

#endif
