//! The few functions of PocketSphinx 5prealpha (and sphinxbase) the decoder calls.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, c_void};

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
pub struct ps_nbest_t {
    _private: [u8; 0],
}
#[repr(C)]
pub struct ps_seg_t {
    _private: [u8; 0],
}

// pocketsphinx.h, ps_search.h (pocketsphinx 5prealpha)
#[link(name = "pocketsphinx")]
extern "C" {
    pub fn ps_args() -> *const arg_t;
    pub fn ps_init(config: *mut cmd_ln_t) -> *mut ps_decoder_t;
    pub fn ps_free(ps: *mut ps_decoder_t) -> c_int;
    pub fn ps_start_stream(ps: *mut ps_decoder_t) -> c_int;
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
    pub fn ps_nbest(ps: *mut ps_decoder_t) -> *mut ps_nbest_t;
    pub fn ps_nbest_next(nbest: *mut ps_nbest_t) -> *mut ps_nbest_t;
    pub fn ps_nbest_hyp(nbest: *mut ps_nbest_t, out_score: *mut i32) -> *const c_char;
    pub fn ps_nbest_free(nbest: *mut ps_nbest_t);
    pub fn ps_set_jsgf_string(
        ps: *mut ps_decoder_t,
        name: *const c_char,
        jsgf: *const c_char,
    ) -> c_int;
    pub fn ps_set_search(ps: *mut ps_decoder_t, name: *const c_char) -> c_int;
    pub fn ps_get_search(ps: *mut ps_decoder_t) -> *const c_char;
    pub fn ps_seg_iter(ps: *mut ps_decoder_t) -> *mut ps_seg_t;
    pub fn ps_seg_next(seg: *mut ps_seg_t) -> *mut ps_seg_t;
    pub fn ps_seg_prob(
        seg: *mut ps_seg_t,
        out_ascr: *mut i32,
        out_lscr: *mut i32,
        out_lback: *mut i32,
    ) -> i32;
    pub fn ps_seg_frames(seg: *mut ps_seg_t, out_sf: *mut c_int, out_ef: *mut c_int);
}

// cmd_ln.h, err.h (sphinxbase 5prealpha)
#[link(name = "sphinxbase")]
extern "C" {
    pub fn cmd_ln_parse_r(
        inout: *mut cmd_ln_t,
        defn: *const arg_t,
        argc: i32,
        argv: *mut *mut c_char,
        strict: i32,
    ) -> *mut cmd_ln_t;
    pub fn cmd_ln_free_r(cmdln: *mut cmd_ln_t) -> c_int;
    pub fn err_set_logfp(stream: *mut c_void);
    pub fn err_set_logfile(path: *const c_char) -> c_int;
}

// stdio.h: the library's log is a buffered FILE.
extern "C" {
    pub fn fflush(stream: *mut c_void) -> c_int;
}
