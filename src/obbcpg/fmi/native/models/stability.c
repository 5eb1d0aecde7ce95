/* The support polygon and stability margin of stability.h; each function names the Python it ports. */
#include "stability.h"

#include <math.h>

/* no fused multiply-add: each operation rounds once, as Python's do (gcc: -ffp-contract=off) */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

typedef struct {
    double x, y;
} Point;

/* stability.feet: foot = hip + L * (sin phi, +cos phi left / -cos phi right) */
static Point foot(const BodyGeometry *g, int leg, double phi)
{
    double side = leg < 3 ? 1.0 : -1.0;
    Point p = {g->hip_x[leg % 3] + g->leg_length * sin(phi), side * (g->hip_y + g->leg_length * cos(phi))};
    return p;
}

/* stability._cross: z of (a - o) x (b - o), > 0 counter-clockwise */
static double cross(Point o, Point a, Point b)
{
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

/* stability._distance */
static double distance(Point p, Point q)
{
    double dx = p.x - q.x, dy = p.y - q.y;
    return sqrt(dx * dx + dy * dy);
}

/* stability.segment_distance: from p to the segment a-b */
static double segment_distance(Point p, Point a, Point b)
{
    double dx = b.x - a.x, dy = b.y - a.y;
    double t = ((p.x - a.x) * dx + (p.y - a.y) * dy) / (dx * dx + dy * dy);
    Point q;
    t = t > 0.0 ? t : 0.0; /* max(0.0, t), then min(1.0, t), as Python picks */
    t = t < 1.0 ? t : 1.0;
    q.x = a.x + t * dx;
    q.y = a.y + t * dy;
    return distance(p, q);
}

static int before(Point a, Point b) /* tuple order: x, then y */
{
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

/* Room for the corners convex_hull may write: 2 * STABILITY_N_LEGS - 2, which points that
 * compare as no numbers do (NaN: nothing is popped) reach; finite points give at most n. */
#define HULL_MAX (2 * STABILITY_N_LEGS)

/* stability.convex_hull: sorted(set(points)), Andrew's monotone chain popping on cross <= 0;
 * writes the corners counter-clockwise into hull[HULL_MAX], returns their count; n (at
 * most STABILITY_N_LEGS) points, whatever their values */
static int convex_hull(const Point *points, int n, Point hull[HULL_MAX])
{
    Point pts[STABILITY_N_LEGS], chain[HULL_MAX];
    int i, j, count = 0, size = 0, pass;
    for (i = 0; i < n; i++) { /* insertion sort, exact duplicates dropped */
        Point p = points[i];
        for (j = 0; j < count && before(pts[j], p); j++)
            ;
        if (j < count && pts[j].x == p.x && pts[j].y == p.y)
            continue;
        for (int k = count; k > j; k--)
            pts[k] = pts[k - 1];
        pts[j] = p;
        count++;
    }
    if (count < 3) {
        for (i = 0; i < count; i++)
            hull[i] = pts[i];
        return count;
    }
    for (pass = 0; pass < 2; pass++) { /* lower chain, then upper: each but its last point kept */
        int start = size;
        for (i = 0; i < count; i++) {
            Point p = pts[pass ? count - 1 - i : i];
            while (size - start >= 2 && cross(chain[size - 2], chain[size - 1], p) <= 0)
                size--;
            chain[size++] = p;
        }
        size--;
    }
    for (i = 0; i < size; i++)
        hull[i] = chain[i];
    return size;
}

/* stability.signed_margin, support not empty */
static double signed_margin(const Point *support, int n, Point com)
{
    Point hull[HULL_MAX];
    int corners = convex_hull(support, n, hull), edges = corners > 2 ? corners : 1, i;
    double outside, inside = 0.0;
    if (corners == 1)
        return -distance(com, hull[0]);
    for (i = 0; i < edges; i++) { /* min() keeps the first of equals; the value is the same */
        double d = segment_distance(com, hull[i], hull[(i + 1) % corners]);
        outside = i ? fmin(outside, d) : d;
    }
    outside = -outside;
    if (corners == 2)
        return outside;
    for (i = 0; i < edges; i++) {
        Point a = hull[i], b = hull[(i + 1) % corners];
        double d = cross(a, b, com) / distance(a, b);
        inside = i ? fmin(inside, d) : d;
    }
    return inside > 0 ? inside : outside;
}

double stability_margin(const BodyGeometry *g, const double angle[STABILITY_N_LEGS],
                        const unsigned char stance[STABILITY_N_LEGS])
{
    Point feet[STABILITY_N_LEGS], support[STABILITY_N_LEGS], com = {g->com_x, 0.0};
    int leg, n = 0;
    for (leg = 0; leg < STABILITY_N_LEGS; leg++) {
        feet[leg] = foot(g, leg, angle[leg]);
        if (stance[leg])
            support[n++] = feet[leg];
    }
    if (!n) {
        double nearest = distance(com, feet[0]);
        for (leg = 1; leg < STABILITY_N_LEGS; leg++)
            nearest = fmin(nearest, distance(com, feet[leg]));
        return -nearest;
    }
    return signed_margin(support, n, com);
}

double stability_support_margin(const double support[][2], int n, double com_x, double com_y)
{
    Point points[STABILITY_N_LEGS], com = {com_x, com_y};
    int i;
    if (n < 1 || n > STABILITY_N_LEGS)
        return NAN;
    for (i = 0; i < n; i++) {
        points[i].x = support[i][0];
        points[i].y = support[i][1];
    }
    return signed_margin(points, n, com);
}
