// Happens-before annotations for race checkers (valgrind's helgrind and DRD). Rust's channels
// and mutexes synchronise through atomics and futexes, which these checkers do not follow: a
// value handed from one thread to another through them looks like a race. When valgrind's
// header is present the two calls tell the checker where the hand-off is; natively they cost a
// few instructions and do nothing. Neither can throw.
#include "visp_shim.h"

#if __has_include(<valgrind/helgrind.h>)
#include <valgrind/helgrind.h>
#else
#define ANNOTATE_HAPPENS_BEFORE(token) ((void)(token))
#define ANNOTATE_HAPPENS_AFTER(token) ((void)(token))
#endif

extern "C" {

void vs_handoff_before(const void *token) { ANNOTATE_HAPPENS_BEFORE(token); }

void vs_handoff_after(const void *token) { ANNOTATE_HAPPENS_AFTER(token); }

}  // extern "C"
