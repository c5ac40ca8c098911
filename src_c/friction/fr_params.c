/* Parameter validation messages (see fr_params.h). */
#include "fr_params.h"

#include <math.h>
#include <stdio.h>

/* A parameter value as text: %.16g, or nan / inf / -inf. */
static void format_value(char *buf, size_t len, double x) {
    if (isnan(x))
        snprintf(buf, len, "nan");
    else if (isinf(x))
        snprintf(buf, len, x > 0 ? "inf" : "-inf");
    else
        snprintf(buf, len, "%.16g", x);
}

/* Lower-bound check of one parameter, finite values only. */
int fr_check_lower_bound(const char *name, double value, double bound, const char *bound_name, int strict,
                         const char *unit, char *msg, size_t msg_len) {
    if (isfinite(value) && (strict ? value > bound : value >= bound)) return 0;
    if (msg != NULL && msg_len > 0) {
        char v[32], b[32], bn[64];
        format_value(v, sizeof v, value);
        format_value(b, sizeof b, bound);
        if (bound_name != NULL)
            snprintf(bn, sizeof bn, "%s = %s", bound_name, b);
        else
            snprintf(bn, sizeof bn, "%s", b);
        snprintf(msg, msg_len, "parameter %s = %s is out of range: must be %s%s %s (%s)", name, v,
                 isfinite(value) ? "" : "finite and ", strict ? ">" : ">=", bn, unit);
    }
    return 1;
}

/* The message of a valid parameter set: empty. */
int fr_params_ok(char *msg, size_t msg_len) {
    if (msg != NULL && msg_len > 0) msg[0] = '\0';
    return 0;
}
