/* Static stability of the hexapod in C: exactly obbcpg's core/stability.py (feet from the
 * hips, the convex hull of the stance feet, the signed stability margin), with the same
 * IEEE double operations in the same order, so the margin has the Python's bits.
 *
 * Build with -ffp-contract=off (and no -ffast-math).
 */
#ifndef OBBCPG_STABILITY_H
#define OBBCPG_STABILITY_H

#define STABILITY_N_LEGS 6 /* L1 L2 L3 R1 R2 R3 */

/* The body geometry (m, body frame: x forward, y left, origin between the middle hips). */
typedef struct {
    double leg_length; /* hip to foot */
    double hip_x[3];   /* front, middle, hind row */
    double hip_y;      /* every hip's distance from the body axis */
    double com_x;      /* the centre of mass (com_x, 0) */
} BodyGeometry;

/* stability.stability_margin (m): the signed distance of the centre of mass to the support
 * polygon of the feet with stance[leg] set at hip angles angle[leg] (rad, positive forward);
 * > 0 inside (statically stable), <= 0 outside, on an edge, or with fewer than three feet
 * not on one line; no foot down: minus the distance to the nearest of the six feet. */
double stability_margin(const BodyGeometry *g, const double angle[STABILITY_N_LEGS],
                        const unsigned char stance[STABILITY_N_LEGS]);

/* stability.signed_margin (m): the signed distance of the point (com_x, com_y) to the convex
 * hull of support[0..n) (m, any frame; 1 <= n <= STABILITY_N_LEGS, e.g. the contact points of
 * the feet a physics engine finds on the floor); returns NAN for any other n. */
double stability_support_margin(const double support[][2], int n, double com_x, double com_y);

#endif
