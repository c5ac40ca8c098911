/* Parameter validation with messages that name the parameter, its value and the allowed range. */
#ifndef FR_PARAMS_H
#define FR_PARAMS_H

#include <stddef.h>

/* Checks that value is finite and > bound (strict != 0) or >= bound. Returns 0 if so; otherwise writes
 * "parameter <name> = <value> is out of range: must be [finite and ]<op> <bound> (<unit>)" into msg
 * (bound_name, if not NULL, names the bound: "must be >= fc = 2 (N)") and returns 1. */
int fr_check_lower_bound(const char *name, double value, double bound, const char *bound_name, int strict,
                         const char *unit, char *msg, size_t msg_len);

/* Clears msg (if any) and returns 0: the message of a valid parameter set. */
int fr_params_ok(char *msg, size_t msg_len);

#endif
