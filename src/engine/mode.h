/* mode.h — the operating modes (paper section 2) and what each needs: one table.
 *
 * Every question asked of a mode (its name, whether it fires, whether it exchanges air with the
 * tank, how many crank revolutions one of its cycles takes) is answered from the one table in
 * mode.c, in the order of the enum below (ORDER MODE: keep the enum and the table in step).
 */
#ifndef AH_MODE_H
#define AH_MODE_H

typedef enum {
    AH_MODE_OFF = 0,      /* engine stopped and declutched */
    AH_MODE_IDLE,         /* combustion at zero brake torque, declutched */
    AH_MODE_CUTOFF,       /* overrun fuel cut-off: motored with the throttle closed */
    AH_MODE_CONVENTIONAL, /* four-stroke combustion, eqs 46-49 */
    AH_MODE_MOTOR,        /* pneumatic motor, two-stroke, eqs 1-11 */
    AH_MODE_PUMP,         /* pneumatic pump, two-stroke, eqs 12-20 */
    AH_MODE_SUPERCHARGE,  /* pneumatic supercharging, four-stroke, eqs 21-42 */
    AH_MODE_UNDERCHARGE,  /* undercharging (tank charging while firing), eqs 43-45 */
    AH_MODE_COUNT
} ah_mode;

/* What a mode is: one row of the mode table. */
typedef struct {
    const char *name;    /* as scripts and outputs spell it */
    int fires;       /* burns fuel (conventional, supercharge, undercharge, idle) */
    int pneumatic;   /* exchanges air with the tank through the charging valve, so its cycle
                        depends on the tank's pressure and temperature (motor, pump,
                        supercharge, undercharge) */
    int throttled;   /* a four-stroke traction cycle through the intake throttle: it stalls
                        below the clutch's slip speed (cut-off, conventional, supercharge,
                        undercharge) */
    int revolutions; /* crank revolutions per cycle: 1 (two-stroke), 2 (four-stroke), 0 (off) */
} ah_mode_info;

/* The row of mode m (a row named "?" for an out-of-range value). */
const ah_mode_info *ah_mode_get(ah_mode m);
const char *ah_mode_name(ah_mode m);
/* Returns 0 and sets *m when name is a mode name, -1 otherwise. */
int ah_mode_parse(const char *name, ah_mode *m);

#endif
