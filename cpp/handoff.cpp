// Happens-before annotations for race checkers (valgrind's helgrind and DRD). Rust's channels
// and mutexes synchronise through atomics and futexes, which these checkers do not follow: a
// value handed from one thread to another through them looks like a race. When valgrind's
// header is present the two calls tell the checker where the hand-off is; natively they cost a
// few instructions and do nothing. Neither can throw.
#include "visp_shim.h"

#if __has_include(<valgrind/helgrind.h>)
#include <valgrind/helgrind.h>
#define VS_HAS_RACE_ANNOTATIONS 1
#else
#define ANNOTATE_HAPPENS_BEFORE(token) ((void)(token))
#define ANNOTATE_HAPPENS_AFTER(token) ((void)(token))
#define VS_HAS_RACE_ANNOTATIONS 0
#endif

extern "C" {

void vs_handoff_before(const void *token) { ANNOTATE_HAPPENS_BEFORE(token); }

void vs_handoff_after(const void *token) { ANNOTATE_HAPPENS_AFTER(token); }

int vs_race_annotations(void) { return VS_HAS_RACE_ANNOTATIONS; }

}  // extern "C"
