# Sourced by the speech recording scripts: the synthetic voices, by speaker name.
# synth SPEAKER TEXT OUT.wav writes the raw voice as 16 kHz mono 16-bit WAV.
# All are Debian packages (scripts/setup): festival with festvox-kallpc16k, festvox-kdlpc16k,
# festvox-us-slt-hts; espeak-ng; flite (its built-in voices rms, awb, slt).
synth() {
  local speaker=$1 text=$2 wav=$3 raw
  raw=$(mktemp --suffix=.wav)
  case $speaker in
    festival-kal) echo "$text" | text2wave -eval "(voice_kal_diphone)" -o "$raw" ;;
    festival-ked) echo "$text" | text2wave -eval "(voice_ked_diphone)" -o "$raw" ;;
    festival-slt) echo "$text" | text2wave -eval "(voice_cmu_us_slt_arctic_hts)" -o "$raw" ;;
    espeak-en-us) espeak-ng -v en-us -w "$raw" "$text" ;;
    flite-*) flite -voice "${speaker#flite-}" -t "$text" -o "$raw" ;;
    *) echo "synth: unknown speaker $speaker" >&2; rm -f "$raw"; return 1 ;;
  esac
  sox -R "$raw" -r 16000 -c 1 -b 16 "$wav"
  rm -f "$raw"
}

# require TOOL…: stops with a hint when one is missing.
require() {
  local tool
  for tool in "$@"; do
    command -v "$tool" >/dev/null || { echo "$(basename "$0"): $tool missing; run scripts/setup" >&2; exit 1; }
  done
}
