//! The raw C functions, as declared in `pocketsphinx.h`, `ps_search.h` and sphinxbase's
//! `cmd_ln.h` (0.8+5prealpha). Only the few that xsheet calls.
#![allow(unsafe_code, non_camel_case_types, missing_docs)]

use std::os::raw::{c_char, c_int};

#[repr(C)]
pub struct ps_decoder_t {
    _private: [u8; 0],
}
#[repr(C)]
pub struct cmd_ln_t {
    _private: [u8; 0],
}
#[repr(C)]
pub struct arg_t {
    _private: [u8; 0],
}
#[repr(C)]
pub struct ps_seg_t {
    _private: [u8; 0],
}

extern "C" {
    /// Points the process-wide log at `path` (sphinxbase's err.h), closing the file before.
    pub fn err_set_logfile(path: *const c_char) -> i32;
    pub fn ps_args() -> *const arg_t;
    pub fn cmd_ln_parse_r(
        inout: *mut cmd_ln_t,
        defn: *const arg_t,
        argc: i32,
        argv: *const *const c_char,
        strict: c_int,
    ) -> *mut cmd_ln_t;
    pub fn cmd_ln_free_r(cmdln: *mut cmd_ln_t) -> c_int;
    pub fn ps_init(config: *mut cmd_ln_t) -> *mut ps_decoder_t;
    pub fn ps_free(ps: *mut ps_decoder_t) -> c_int;
    pub fn ps_add_word(
        ps: *mut ps_decoder_t,
        word: *const c_char,
        phones: *const c_char,
        update: c_int,
    ) -> c_int;
    pub fn ps_set_jsgf_string(
        ps: *mut ps_decoder_t,
        name: *const c_char,
        jsgf: *const c_char,
    ) -> c_int;
    pub fn ps_set_lm_file(ps: *mut ps_decoder_t, name: *const c_char, path: *const c_char)
        -> c_int;
    pub fn ps_set_allphone_file(
        ps: *mut ps_decoder_t,
        name: *const c_char,
        path: *const c_char,
    ) -> c_int;
    pub fn ps_set_search(ps: *mut ps_decoder_t, name: *const c_char) -> c_int;
    pub fn ps_start_utt(ps: *mut ps_decoder_t) -> c_int;
    pub fn ps_process_raw(
        ps: *mut ps_decoder_t,
        data: *const i16,
        n_samples: usize,
        no_search: c_int,
        full_utt: c_int,
    ) -> c_int;
    pub fn ps_end_utt(ps: *mut ps_decoder_t) -> c_int;
    pub fn ps_get_hyp(ps: *mut ps_decoder_t, out_best_score: *mut i32) -> *const c_char;
    pub fn ps_seg_iter(ps: *mut ps_decoder_t) -> *mut ps_seg_t;
    pub fn ps_seg_next(seg: *mut ps_seg_t) -> *mut ps_seg_t;
    pub fn ps_seg_word(seg: *mut ps_seg_t) -> *const c_char;
    pub fn ps_seg_frames(seg: *mut ps_seg_t, out_sf: *mut c_int, out_ef: *mut c_int);
}
