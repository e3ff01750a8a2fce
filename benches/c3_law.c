/* The paper's C3, (15)-(21), in C: the same operations in the same order as the numba cfunc of
 * examples/c3_compiled_law.py, for benches/laws.py (ratio 5: what numba's code costs over a C
 * compiler's for one law). Built by benches/laws.py with the offsets of the law's params as
 * -D flags (M, M_INV, D, K, EPS, DELTA, H_INV, C: usvcore.LawParams.offset of each block) and
 * -ffp-contract=off, so that a run gives the bits of the built-in dobsmc.
 *
 *   e = eta - eta_d (heading wrapped to (-pi, pi]), s = K e + R(psi) nu - eta_d-dot      (15)
 *   tau = M R^T (K eta_d-dot + eta_d-ddot - R-dot nu - M^-1 (eps sat(s) + C s) - K R nu)
 *         + (C + D) nu - d-hat                                                          (17)
 *   sat(s)_i = clamp(s_i / Delta, -1, 1)                                                (18)
 *   d-hat = Z + H^-1 nu,  Z-dot = H^-1 M^-1 ((C + D) nu - tau - d-hat)               (19)-(21)
 */
#include <math.h>

static const double PI = 3.141592653589793; /* math.pi */

void c3_law(double t, const double *eta, const double *nu, const double *ref,
            const double *z, const double *p, double *tau, double *z_dot, double *d_hat) {
    double c = eta[3], s_ = eta[4], u = nu[0], v = nu[1], r = nu[2];
    double rn0 = c*u - s_*v, rn1 = s_*u + c*v, rn2 = r;
    double e0 = eta[0]-ref[0], e1 = eta[1]-ref[1], e2 = eta[2]-ref[2];
    if (!(e2 > -PI && e2 <= PI)) { /* numba's pi - (pi - e2) % (2 pi): a floored remainder */
        double w = fmod(PI - e2, 2.0*PI);
        if (w < 0) w += 2.0*PI;
        e2 = PI - w;
    }
    double s0 = p[K]*e0 + (rn0-ref[3]), s1 = p[K+1]*e1 + (rn1-ref[4]), s2 = p[K+2]*e2 + (rn2-ref[5]);
    double id = 1.0/p[DELTA];
    double q0 = fmin(fmax(s0*id,-1.0),1.0), q1 = fmin(fmax(s1*id,-1.0),1.0), q2 = fmin(fmax(s2*id,-1.0),1.0);
    double a = p[C+1]*v + p[C+2]*r, b = p[C]*u;
    double f0 = -a*r + (p[D]*u + p[D+1]*v + p[D+2]*r);
    double f1 = b*r + (p[D+3]*u + p[D+4]*v + p[D+5]*r);
    double f2 = (a*u - b*v) + (p[D+6]*u + p[D+7]*v + p[D+8]*r);
    double w0 = p[EPS]*q0 + (-a*s2), w1 = p[EPS+1]*q1 + b*s2, w2 = p[EPS+2]*q2 + (a*s0 - b*s1);
    double mw0 = p[M_INV]*w0 + p[M_INV+1]*w1 + p[M_INV+2]*w2;
    double mw1 = p[M_INV+3]*w0 + p[M_INV+4]*w1 + p[M_INV+5]*w2;
    double mw2 = p[M_INV+6]*w0 + p[M_INV+7]*w1 + p[M_INV+8]*w2;
    double dh0 = z[0] + (p[H_INV]*u + p[H_INV+1]*v + p[H_INV+2]*r);
    double dh1 = z[1] + (p[H_INV+3]*u + p[H_INV+4]*v + p[H_INV+5]*r);
    double dh2 = z[2] + (p[H_INV+6]*u + p[H_INV+7]*v + p[H_INV+8]*r);
    double i0 = p[K]*ref[3] + ref[6] - (-r*rn1) - mw0 - p[K]*rn0;
    double i1 = p[K+1]*ref[4] + ref[7] - (r*rn0) - mw1 - p[K+1]*rn1;
    double i2 = p[K+2]*ref[5] + ref[8] - 0.0 - mw2 - p[K+2]*rn2;
    double b0 = c*i0 + s_*i1, b1 = -s_*i0 + c*i1, b2 = i2;
    double t0 = (p[M]*b0 + p[M+1]*b1 + p[M+2]*b2) + f0 - dh0;
    double t1 = (p[M+3]*b0 + p[M+4]*b1 + p[M+5]*b2) + f1 - dh1;
    double t2 = (p[M+6]*b0 + p[M+7]*b1 + p[M+8]*b2) + f2 - dh2;
    tau[0] = t0; tau[1] = t1; tau[2] = t2;
    double g0 = f0-t0-dh0, g1 = f1-t1-dh1, g2 = f2-t2-dh2;
    double h0 = p[M_INV]*g0 + p[M_INV+1]*g1 + p[M_INV+2]*g2;
    double h1 = p[M_INV+3]*g0 + p[M_INV+4]*g1 + p[M_INV+5]*g2;
    double h2 = p[M_INV+6]*g0 + p[M_INV+7]*g1 + p[M_INV+8]*g2;
    z_dot[0] = p[H_INV]*h0 + p[H_INV+1]*h1 + p[H_INV+2]*h2;
    z_dot[1] = p[H_INV+3]*h0 + p[H_INV+4]*h1 + p[H_INV+5]*h2;
    z_dot[2] = p[H_INV+6]*h0 + p[H_INV+7]*h1 + p[H_INV+8]*h2;
    d_hat[0] = dh0; d_hat[1] = dh1; d_hat[2] = dh2;
}
