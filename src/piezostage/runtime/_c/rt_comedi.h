/*
 * Comedi backend of the piezostage loop runner: one analog output (the amplifier's input) and
 * one analog input (the displacement sensor) through libcomedi's synchronous instructions.
 * Built only where <comedilib.h> exists (Debian: libcomedi-dev); link with -lcomedi.
 */
#ifndef PIEZOSTAGE_RT_COMEDI_H
#define PIEZOSTAGE_RT_COMEDI_H

#ifdef __cplusplus
extern "C" {
#endif

/* cdef-begin */
typedef struct rt_comedi_config {
    const char *device;          /* e.g. "/dev/comedi0" */
    int ao_subdevice;            /* -1: the first analog-output subdevice */
    int ao_channel;
    int ao_range;                /* Comedi range index of the output */
    int ai_subdevice;            /* -1: the first analog-input subdevice */
    int ai_channel;
    int ai_range;                /* Comedi range index of the input */
    int ai_aref;                 /* AREF_GROUND 0, AREF_COMMON 1, AREF_DIFF 2, AREF_OTHER 3 */
    double amplifier_gain;       /* V at the stack per V of DAC output (> 0) */
    double sensor_scale_m_per_v; /* y = sensor_scale_m_per_v * v_adc + sensor_offset_m */
    double sensor_offset_m;
} rt_comedi_config_t;

typedef struct rt_comedi rt_comedi_t;

/* NULL on failure, with a one-line reason in err (err_len bytes). Writes nothing. */
rt_comedi_t *rt_comedi_open(const rt_comedi_config_t *cfg, char *err, int err_len);
/* the physical range of the selected output and input ranges, V */
void rt_comedi_ranges(const rt_comedi_t *c, double *ao_min, double *ao_max, double *ai_min,
                      double *ai_max);
int rt_comedi_read(void *ctx, double *y);    /* m; -1 on a Comedi error; NaN out of range */
int rt_comedi_write(void *ctx, double u);    /* V at the stack; -1 on error or outside range */
void rt_comedi_close(rt_comedi_t *c);
/* cdef-end */

#ifdef __cplusplus
}
#endif

#endif /* PIEZOSTAGE_RT_COMEDI_H */
