/* A test harness for the exported function block as matiec's iec2c translates it.

   It instantiates the block, reads commands from stdin, sets the block's inputs and the
   PLC clock (__CURRENT_TIME, which the standard TON reads as the Beremiz runtime sets it
   each cycle), calls the block once per "c" command and prints its state and set-points.
   block_io.h, written by the test beside the generated POUS.c, names the block's type,
   its drive outputs and its tables:

     FB_TYPE, FB_INIT, FB_BODY      the block's C type and functions
     N_OUTPUTS                      drives
     OUTPUT(fb, k)                  drive k's speed reference (a REAL)
     SET_TABLE(fb, k, i, x)         value i of table k (start tables, then stop tables)

   Commands, one a line:

     in START STOP ABORT   bStart, bStop, bAbort (0 or 1), held until changed
     flag V                bTablesValid
     crc V                 dwTablesCrc (unsigned decimal)
     per V                 nCheckPerCall
     decel X               rDecel
     tab K I HEX           value I of table K, as the REAL's bit pattern
     c DT_NS               advance the clock by DT_NS nanoseconds, call the block once

   Each call prints: clock (ns) nState nError bBusy bDone bStopping bStopped bAborted
   bChecking CRC-so-far rTime_s and the drives' references (%.9g: REALs read back exactly).
*/
#include <stdio.h>
#include <stdint.h>
#include <string.h>
#include "POUS.h"
#include "POUS.c"
#include "block_io.h"

TIME __CURRENT_TIME;
BOOL __DEBUG;

static float float_of(uint32_t w) { float f; memcpy(&f, &w, 4); return f; }

static void advance_clock(long long dt_ns) {
    long long ns = (long long)__CURRENT_TIME.tv_nsec + dt_ns;
    __CURRENT_TIME.tv_sec += ns / 1000000000LL;
    __CURRENT_TIME.tv_nsec = ns % 1000000000LL;
}

int main(void) {
    static FB_TYPE fb;
    char cmd[16];
    FB_INIT(&fb, 0);
    __CURRENT_TIME.tv_sec = 1000;  /* a clock that has been running: the block uses differences */
    __CURRENT_TIME.tv_nsec = 0;
    while (scanf("%15s", cmd) == 1) {
        if (!strcmp(cmd, "in")) {
            int start, stop, abort_;
            if (scanf("%d %d %d", &start, &stop, &abort_) != 3) return 2;
            fb.BSTART.value = start; fb.BSTOP.value = stop; fb.BABORT.value = abort_;
        } else if (!strcmp(cmd, "flag")) {
            int v; if (scanf("%d", &v) != 1) return 2;
            fb.BTABLESVALID.value = v;
        } else if (!strcmp(cmd, "crc")) {
            unsigned long v; if (scanf("%lu", &v) != 1) return 2;
            fb.DWTABLESCRC.value = (DWORD)v;
        } else if (!strcmp(cmd, "per")) {
            long v; if (scanf("%ld", &v) != 1) return 2;
            fb.NCHECKPERCALL.value = v;
        } else if (!strcmp(cmd, "decel")) {
            double v; if (scanf("%lf", &v) != 1) return 2;
            fb.RDECEL.value = (REAL)v;
        } else if (!strcmp(cmd, "tab")) {
            int k, i; unsigned w;
            if (scanf("%d %d %x", &k, &i, &w) != 3) return 2;
            SET_TABLE(fb, k, i, float_of(w));
        } else if (!strcmp(cmd, "c")) {
            long long dt_ns;
            if (scanf("%lld", &dt_ns) != 1) return 2;
            advance_clock(dt_ns);
            FB_BODY(&fb);
            printf("%lld %d %d %d %d %d %d %d %d %u %.9g",
                   (long long)__CURRENT_TIME.tv_sec * 1000000000LL + __CURRENT_TIME.tv_nsec,
                   (int)fb.NSTATE.value, (int)fb.NERROR.value, (int)fb.BBUSY.value,
                   (int)fb.BDONE.value, (int)fb.BSTOPPING.value, (int)fb.BSTOPPED.value,
                   (int)fb.BABORTED.value, (int)fb.BCHECKING.value,
                   (unsigned)(fb.DWCRC.value ^ 0xFFFFFFFFu), (double)fb.RTIME_S.value);
            for (int k = 0; k < N_OUTPUTS; k++) printf(" %.9g", (double)OUTPUT(fb, k));
            printf("\n");
        } else {
            fprintf(stderr, "unknown command %s\n", cmd);
            return 2;
        }
    }
    return 0;
}
