// vpQuadProg::solveQPi behind vs_quadprog_solve_qpi.
#include "shim_common.hpp"

#include <visp3/core/vpQuadProg.h>

extern "C" {

int vs_quadprog_solve_qpi(const double *q_matrix, const double *r, size_t rows, size_t n, const double *c_matrix,
                          const double *d, size_t constraints, double *x, int *feasible, vs_error *err) {
  VS_REQUIRE(q_matrix != nullptr && r != nullptr && x != nullptr && feasible != nullptr, err,
             "null cost, output or flag");
  VS_REQUIRE(constraints == 0 || (c_matrix != nullptr && d != nullptr), err, "null constraint matrix");
  VS_REQUIRE(rows > 0 && n > 0, err, "empty cost");
  VS_TRY {
    vpMatrix Q(static_cast<unsigned int>(rows), static_cast<unsigned int>(n));
    vs::to_matrix(q_matrix, Q);
    vpMatrix C(static_cast<unsigned int>(constraints), static_cast<unsigned int>(n));
    if (constraints > 0) vs::to_matrix(c_matrix, C);
    vpColVector rv = vs::to_column(r, static_cast<unsigned int>(rows));
    vpColVector dv(static_cast<unsigned int>(constraints));
    for (size_t i = 0; i < constraints; ++i) dv[static_cast<unsigned int>(i)] = d[i];
    vpColVector solution(static_cast<unsigned int>(n));
    vpQuadProg qp;
    *feasible = qp.solveQPi(Q, rv, C, dv, solution) ? 1 : 0;
    if (*feasible) vs::from_column(solution, x);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
