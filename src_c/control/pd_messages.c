/* Three-pulse design: status names and messages (Kim & Singh 2005); see pd_internal.h and pulse_design.h. */
#include "pd_internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* ------------------------------------------------------------------------------------------------ */
/* messages                                                                                          */

void pd_msg_append(char *buf, size_t cap, const char *fmt, ...)
{
    size_t len = strlen(buf);
    va_list ap;
    if (len + 1 >= cap) return;
    va_start(ap, fmt);
    vsnprintf(buf + len, cap - len, fmt, ap);
    va_end(ap);
}

void pd_msg_end(char *buf)
{
    size_t len = strlen(buf);
    if (len >= 2 && buf[len - 2] == ';' && buf[len - 1] == ' ') buf[len - 2] = '\0';
}

PulseStatus pd_fail(PulseDesign *out, PulseStatus st, const char *fmt, ...)
{
    va_list ap;
    out->status = st;
    va_start(ap, fmt);
    vsnprintf(out->message, sizeof out->message, fmt, ap);
    va_end(ap);
    return st;
}

const char *pulse_status_name(PulseStatus s)
{
    switch (s) {
    case PD_OK: return "PD_OK";
    case PD_BAD_INPUT: return "PD_BAD_INPUT";
    case PD_ILL_CONDITIONED: return "PD_ILL_CONDITIONED";
    case PD_NO_COAST_SOLUTION: return "PD_NO_COAST_SOLUTION";
    case PD_NO_CONVERGENCE: return "PD_NO_CONVERGENCE";
    case PD_A0_BELOW_STATIC: return "PD_A0_BELOW_STATIC";
    case PD_AMPLITUDE_ABOVE_MAX: return "PD_AMPLITUDE_ABOVE_MAX";
    case PD_VELOCITY_NOT_POSITIVE: return "PD_VELOCITY_NOT_POSITIVE";
    }
    return "PD_UNKNOWN";
}
