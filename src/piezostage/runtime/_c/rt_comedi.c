/*
 * Comedi backend of the piezostage loop runner (see rt_comedi.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "rt_comedi.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <comedilib.h>

struct rt_comedi {
    comedi_t *dev;
    unsigned int ao_sub, ao_chan, ao_range;
    unsigned int ai_sub, ai_chan, ai_range;
    unsigned int ai_aref;
    comedi_range ao_rng, ai_rng;
    lsampl_t ao_max, ai_max;
    double gain, scale, offset;
};

static int rt_pick(comedi_t *dev, int wanted, int type, const char *what, unsigned int *out,
                   char *err, int err_len)
{
    int s = wanted;
    if (s < 0) {
        s = comedi_find_subdevice_by_type(dev, type, 0);
        if (s < 0) {
            snprintf(err, (size_t)err_len, "the device has no %s subdevice", what);
            return -1;
        }
    } else if (s >= comedi_get_n_subdevices(dev) || comedi_get_subdevice_type(dev, (unsigned)s)
               != type) {
        snprintf(err, (size_t)err_len, "subdevice %d is not an %s subdevice of this device", s,
                 what);
        return -1;
    }
    *out = (unsigned int)s;
    return 0;
}

static int rt_channel(comedi_t *dev, unsigned int sub, int chan, int range, const char *what,
                      comedi_range *rng, lsampl_t *maxdata, char *err, int err_len)
{
    int n = comedi_get_n_channels(dev, sub);
    comedi_range *r;
    if (chan < 0 || chan >= n) {
        snprintf(err, (size_t)err_len, "%s channel %d: valid range is 0 to %d", what, chan, n - 1);
        return -1;
    }
    n = comedi_get_n_ranges(dev, sub, (unsigned)chan);
    if (range < 0 || range >= n) {
        snprintf(err, (size_t)err_len, "%s range %d: valid range is 0 to %d", what, range, n - 1);
        return -1;
    }
    r = comedi_get_range(dev, sub, (unsigned)chan, (unsigned)range);
    if (r == NULL) {
        snprintf(err, (size_t)err_len, "%s range %d: %s", what, range,
                 comedi_strerror(comedi_errno()));
        return -1;
    }
    if (r->unit != UNIT_volt) {
        snprintf(err, (size_t)err_len, "%s range %d is not in volts", what, range);
        return -1;
    }
    *rng = *r;
    *maxdata = comedi_get_maxdata(dev, sub, (unsigned)chan);
    return 0;
}

rt_comedi_t *rt_comedi_open(const rt_comedi_config_t *cfg, char *err, int err_len)
{
    rt_comedi_t *c;
    comedi_t *dev;
    if (!(cfg->amplifier_gain > 0.0) || !isfinite(cfg->amplifier_gain)
        || !isfinite(cfg->sensor_scale_m_per_v) || cfg->sensor_scale_m_per_v == 0.0
        || !isfinite(cfg->sensor_offset_m) || cfg->ai_aref < 0 || cfg->ai_aref > 3) {
        snprintf(err, (size_t)err_len, "invalid amplifier gain, sensor scale, offset or aref");
        return NULL;
    }
    dev = comedi_open(cfg->device);
    if (dev == NULL) {
        snprintf(err, (size_t)err_len, "cannot open Comedi device %s (%s)", cfg->device,
                 comedi_strerror(comedi_errno()));
        return NULL;
    }
    c = (rt_comedi_t *)malloc(sizeof *c);
    if (c == NULL) {
        comedi_close(dev);
        snprintf(err, (size_t)err_len, "out of memory");
        return NULL;
    }
    c->dev = dev;
    if (rt_pick(dev, cfg->ao_subdevice, COMEDI_SUBD_AO, "analog-output", &c->ao_sub, err,
                err_len)
        || rt_pick(dev, cfg->ai_subdevice, COMEDI_SUBD_AI, "analog-input", &c->ai_sub, err,
                   err_len)
        || rt_channel(dev, c->ao_sub, cfg->ao_channel, cfg->ao_range, "output", &c->ao_rng,
                      &c->ao_max, err, err_len)
        || rt_channel(dev, c->ai_sub, cfg->ai_channel, cfg->ai_range, "input", &c->ai_rng,
                      &c->ai_max, err, err_len)) {
        comedi_close(dev);
        free(c);
        return NULL;
    }
    c->ao_chan = (unsigned)cfg->ao_channel;
    c->ao_range = (unsigned)cfg->ao_range;
    c->ai_chan = (unsigned)cfg->ai_channel;
    c->ai_range = (unsigned)cfg->ai_range;
    c->ai_aref = (unsigned)cfg->ai_aref;
    c->gain = cfg->amplifier_gain;
    c->scale = cfg->sensor_scale_m_per_v;
    c->offset = cfg->sensor_offset_m;
    /* a reading at either end of the ADC's range is not a measurement: NaN */
    comedi_set_global_oor_behavior(COMEDI_OOR_NAN);
    return c;
}

void rt_comedi_ranges(const rt_comedi_t *c, double *ao_min, double *ao_max, double *ai_min,
                      double *ai_max)
{
    *ao_min = c->ao_rng.min;
    *ao_max = c->ao_rng.max;
    *ai_min = c->ai_rng.min;
    *ai_max = c->ai_rng.max;
}

int rt_comedi_read(void *ctx, double *y)
{
    rt_comedi_t *c = (rt_comedi_t *)ctx;
    lsampl_t d;
    comedi_range rng = c->ai_rng;
    if (comedi_data_read(c->dev, c->ai_sub, c->ai_chan, c->ai_range, c->ai_aref, &d) < 0)
        return -1;
    *y = c->scale * comedi_to_phys(d, &rng, c->ai_max) + c->offset;
    return 0;
}

int rt_comedi_write(void *ctx, double u)
{
    rt_comedi_t *c = (rt_comedi_t *)ctx;
    comedi_range rng = c->ao_rng;
    double v = u / c->gain;
    if (!(v >= c->ao_rng.min && v <= c->ao_rng.max)) return -1;
    if (comedi_data_write(c->dev, c->ao_sub, c->ao_chan, c->ao_range, AREF_GROUND,
                          comedi_from_phys(v, &rng, c->ao_max)) < 0)
        return -1;
    return 0;
}

void rt_comedi_close(rt_comedi_t *c)
{
    if (c == NULL) return;
    comedi_close(c->dev);
    free(c);
}
