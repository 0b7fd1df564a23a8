/* Row-block assembler for FRAME and LOAD_DEM (rowasm.h). */
#include <stddef.h>

#include "hda/hda_status.h"
#include "link/rowasm.h"

void hda_rowasm_init(hda_rowasm_t *a, uint16_t apid)
{
    if (a == NULL) {
        return;
    }
    a->key.id = 0u;
    a->key.rows = 0u;
    a->key.cols = 0u;
    a->key.format = 0u;
    a->key.extra = 0u;
    a->next_row = 0u;
    a->last_ms = 0u;
    a->apid = apid;
    a->active = 0u;
}

static int same_key(const hda_rowasm_key_t *x, const hda_rowasm_key_t *y)
{
    return x->id == y->id && x->rows == y->rows && x->cols == y->cols && x->format == y->format &&
           x->extra == y->extra;
}

int hda_rowasm_block(hda_rowasm_t *a, const hda_rowasm_key_t *key, uint32_t row0, uint32_t nrows,
                     uint32_t now_ms, uint32_t *flags)
{
    if (flags != NULL) {
        *flags = 0u;
    }
    if (a == NULL || key == NULL) {
        return HDA_ERR_NULL;
    }
    if (nrows == 0u || key->rows == 0u || row0 >= key->rows || nrows > (uint32_t)key->rows - row0) {
        return HDA_ERR_RANGE; /* the assembly (if any) is left as it was */
    }
    if (row0 == 0u) {
        if (a->active && flags != NULL) {
            *flags = HDA_ROWASM_FLAG_RESTARTED;
        }
        a->key = *key;
        a->active = 1u;
        a->next_row = 0u;
    } else if (!a->active || row0 != a->next_row || !same_key(&a->key, key)) {
        a->active = 0u;
        return HDA_ERR_SEQUENCE;
    }
    a->last_ms = now_ms;
    a->next_row = row0 + nrows;
    if (a->next_row >= a->key.rows) {
        a->active = 0u;
        return HDA_ROWASM_DONE;
    }
    return HDA_ROWASM_MORE;
}

int hda_rowasm_expired(const hda_rowasm_t *a, uint32_t now_ms, uint32_t timeout_ms)
{
    return a != NULL && a->active && (uint32_t)(now_ms - a->last_ms) >= timeout_ms;
}

int hda_rowasm_abort(hda_rowasm_t *a)
{
    int was;
    if (a == NULL) {
        return 0;
    }
    was = a->active != 0u;
    a->active = 0u;
    return was;
}
