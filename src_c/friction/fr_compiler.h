/* Inlining hints for the friction cores' hot paths (GCC and Clang; plain C elsewhere). Internal: not read by cffi. */
#ifndef FR_COMPILER_H
#define FR_COMPILER_H

#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline))
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define NOINLINE
#define ALWAYS_INLINE inline
#endif

#endif
