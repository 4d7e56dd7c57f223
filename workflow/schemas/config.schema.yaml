$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  E2H workflow configuration (preset ⊕ config.yaml ⊕ --config). Every choice the pipeline makes
  is a key here, with its default.
type: object
additionalProperties: false
required: [vocabulary]
properties:
  preset:
    description: Data-size and budget preset (workflow/presets/NAME.yaml) put under this config.
    type: string
    enum: [tiny, default, full, paper]
    default: default
  seed:
    description: Root seed of every random choice (data synthesis, splits, model init).
    type: integer
    minimum: 0
    default: 20261213
  results_dir:
    description: Where all outputs go (relative to the working directory).
    type: string
    default: results
  resources_dir:
    description: Where generated inputs (the synthetic datasets) go.
    type: string
    default: resources

  vocabulary:
    type: object
    additionalProperties: false
    required: [words, subset6]
    properties:
      words:
        description: The motion keywords of the full vocabulary (24 in the paper).
        type: array
        items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
        minItems: 2
        uniqueItems: true
      subset6:
        description: The 6-word subset (must be drawn from words; fewer words for real data with fewer classes).
        type: array
        items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
        minItems: 2
        uniqueItems: true
      motion:
        description: >
          Word → the motion keyword the robot performs when that word is decoded (e.g.
          {left_fist: punching, right_fist: waving} for a motor-imagery recording). A word not
          named maps to itself. Checked when the DAG is built: every word's motion must be one the
          motion source has (the synthetic library's generators, or clips of an AMASS/BVH source).
        type: object
        additionalProperties: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
        default: {}

  eeg:
    type: object
    default: {}
    additionalProperties: false
    properties:
      bids_root:
        description: BIDS root of a real EEG dataset; null uses the generated synthetic dataset.
        type: [string, "null"]
        default: null
      task:
        description: >
          BIDS task label(s) to read. null reads every task found (the synthetic data has task
          silentspeech).
        type: [string, array, "null"]
        items: {type: string}
        default: null
      subjects:
        description: Subject labels to process (without "sub-"); null means all in the dataset.
        type: [array, "null"]
        items: {type: string}
        default: null
      keyword_map:
        description: >
          trial_type value in events.tsv → keyword. null maps every trial_type that is a
          vocabulary word to itself and ignores the rest (fixation, baseline, ...).
        type: [object, "null"]
        additionalProperties: {type: string}
        default: null
      montage:
        description: >
          Name of an MNE standard montage for electrode positions (e.g. biosemi128,
          colin27_1005); null uses electrodes.tsv when the dataset has one, else colin27_1005 (the 10-05 system).
        type: [string, "null"]
        default: null
      normalize_channel_names:
        description: >
          Strip padding dots/spaces from channel names ("Fc5." → "Fc5") and match them
          case-insensitively to the montage ("Fc5" → "FC5").
        type: boolean
        default: true
      channel_rename:
        description: Explicit channel renames applied after normalisation (old → new).
        type: object
        additionalProperties: {type: string}
        default: {}
      line_freq:
        description: Mains frequency in Hz; null reads PowerLineFrequency from the BIDS sidecar.
        type: [number, "null"]
        enum: [50, 60, null]
        default: null

  synth:
    type: object
    default: {}
    additionalProperties: false
    properties:
      eeg:
        description: The synthetic E2H-like EEG dataset (written as BIDS under resources_dir).
        type: object
        default: {}
        additionalProperties: false
        properties:
          n_subjects: {description: Number of subjects., type: integer, minimum: 1, maximum: 100, default: 3}
          n_sessions: {description: Sessions per subject., type: integer, minimum: 1, maximum: 20, default: 2}
          runs_per_session: {description: Runs (recording blocks) per session., type: integer, minimum: 1, maximum: 50, default: 1}
          n_repetitions:
            description: Cues per keyword per subject, spread evenly over sessions and runs.
            type: integer
            minimum: 2
            maximum: 1000
            default: 20
          n_channels:
            description: Number of EEG channels; positions from the BioSemi montage of that size.
            type: integer
            enum: [16, 32, 64, 128, 160, 256]
            default: 64
          sfreq:
            description: Sampling rate in Hz (>= 250 so the 1–100 Hz ICA band fits below Nyquist).
            type: number
            minimum: 250
            maximum: 4096
            default: 250.0
          line_freq: {description: Mains frequency in Hz., type: number, enum: [50, 60], default: 50}
          format:
            description: BIDS raw data format written.
            type: string
            enum: [BrainVision, EDF]
            default: BrainVision
          save_clean:
            description: >
              Also save the artefact-free copy of every run under derivatives/synth (ground truth
              for the preprocessing validation; it can always be regenerated from the seed).
            type: boolean
            default: true
          oracle_folds: {description: Cross-validation folds of the oracle classifier., type: integer, minimum: 2, maximum: 20, default: 5}
          protocol:
            description: Trial timing of the paper's silent-speech protocol, seconds.
            type: object
            default: {}
            additionalProperties: false
            properties:
              baseline_s: {description: Relaxed baseline at the start of each session., type: number, minimum: 0, default: 10.0}
              fixation_s: {description: Fixation cross before each cue., type: number, minimum: 0, default: 1.5}
              cue_s: {description: Visual keyword cue., type: number, exclusiveMinimum: 0, default: 0.5}
              speech_s: {description: Silent-speech window after the cue., type: number, exclusiveMinimum: 0, default: 1.5}
              iti_s:
                description: Inter-trial interval, uniform jitter [min, max].
                type: array
                items: {type: number, minimum: 0}
                minItems: 2
                maxItems: 2
                default: [0.5, 1.0]
          background:
            type: object
            default: {}
            additionalProperties: false
            properties:
              n_sources: {description: Cortical 1/f sources mixed through a spherical head model., type: integer, minimum: 4, maximum: 2000, default: 80}
              rms_uv: {description: Median channel RMS of the background, µV., type: number, exclusiveMinimum: 0, default: 15.0}
              exponent_range:
                description: Range of the 1/f^β spectral exponent β of the sources.
                type: array
                items: {type: number, minimum: 0, maximum: 3}
                minItems: 2
                maxItems: 2
                default: [1.0, 2.0]
              alpha_rms_uv: {description: Posterior alpha RMS at its peak channel, µV., type: number, minimum: 0, default: 8.0}
              beta_burst_rate_hz: {description: Central beta bursts per second., type: number, minimum: 0, default: 0.5}
              sensor_noise_uv: {description: White sensor noise RMS per channel, µV., type: number, minimum: 0, default: 1.5}
          artefacts:
            type: object
            default: {}
            additionalProperties: false
            properties:
              blink_rate_per_min: {type: number, minimum: 0, default: 12.0}
              blink_amplitude_uv: {description: Peak at Fp1/Fp2-like channels., type: number, minimum: 0, default: 150.0}
              saccade_rate_per_min: {type: number, minimum: 0, default: 6.0}
              saccade_amplitude_uv: {type: number, minimum: 0, default: 40.0}
              muscle_rate_per_min: {type: number, minimum: 0, default: 3.0}
              muscle_amplitude_uv: {description: RMS of a 20–100 Hz burst at temporal channels., type: number, minimum: 0, default: 40.0}
              muscle_tonic_uv: {description: RMS of continuous low-level 20–100 Hz EMG at temporal channels., type: number, minimum: 0, default: 4.0}
              cardiac_bpm: {type: number, minimum: 30, maximum: 200, default: 68.0}
              cardiac_amplitude_uv: {description: QRS peak at the strongest channel., type: number, minimum: 0, default: 8.0}
              line_noise_uv: {description: Mains amplitude (harmonics smaller)., type: number, minimum: 0, default: 12.0}
              drift_uv: {description: Slow drift RMS (< 0.1 Hz)., type: number, minimum: 0, default: 30.0}
              n_bad_channels: {description: Channels per subject made bad (noisy or flat)., type: integer, minimum: 1, maximum: 16, default: 2}
          signal:
            description: The keyword-specific pattern in the silent-speech window.
            type: object
            default: {}
            additionalProperties: false
            properties:
              snr_db_range:
                description: >
                  Per-subject SNR (dB) drawn uniformly from this range: power of the keyword pattern
                  over background power in its bands and topography, so subjects differ in
                  difficulty.
                type: array
                items: {type: number, minimum: -40, maximum: 40}
                minItems: 2
                maxItems: 2
                default: [-31.0, -24.0]
              n_task_sources: {description: Language/motor sources that carry the keyword pattern., type: integer, minimum: 2, maximum: 32, default: 6}
              bands_hz:
                description: Frequency bands whose power the pattern modulates.
                type: array
                items:
                  type: array
                  items: {type: number, minimum: 0}
                  minItems: 2
                  maxItems: 2
                minItems: 1
                default: [[4, 8], [8, 13], [13, 30], [30, 45]]
              evoked_fraction:
                description: Share of the pattern's amplitude that is phase-locked (evoked).
                type: number
                minimum: 0
                maximum: 1
                default: 0.25
              trial_jitter: {description: Lognormal sigma of the per-trial pattern gain., type: number, minimum: 0, default: 0.3}
              keyword_groups:
                description: >
                  Groups of keywords whose patterns share shared_fraction of their draws (the
                  source mixing of every band, the band amplitudes, the evoked topography and
                  waveform), so that words naming similar movements are confusable. Group name →
                  words; a word may be in one group only; words that are not vocabulary words are
                  ignored, vocabulary words in no group keep independent patterns.
                type: object
                additionalProperties:
                  type: array
                  items: {type: string}
                  uniqueItems: true
                default:
                  locomotion: [running, walking, skipping, hopping, marching, crawling, climbing, swimming]
                  arm_gestures: [waving, clapping, punching, throwing, battle, cowboy]
                  whole_body: [jumping, dancing, kicking, squatting, turning, sitting, bowing, stretching, spinning, lunging]
              shared_fraction:
                description: >
                  Share of a grouped keyword's pattern draws that is common to its group: two words
                  of a group have patterns correlated by this (0 = every keyword independent, 1 =
                  the words of a group are indistinguishable).
                type: number
                minimum: 0
                maximum: 1
                default: 0.0
              session_drift:
                description: >
                  Share of each keyword's pattern (the source mixing of every band and the evoked
                  topography) that is drawn anew for every session, over the same task sources:
                  a subject does not produce quite the same pattern on another day, so a model
                  trained on some sessions meets a shifted pattern on the next (0 = every session
                  alike, 1 = nothing in common across sessions). Fresh closed-loop trials of a
                  session the decoders never saw (closedloop.fresh.session) then model a new day.
                type: number
                minimum: 0
                exclusiveMaximum: 1
                default: 0.0

  preprocess:
    description: EEG preprocessing (bad channels, line noise, re-reference, ICA + ICLabel, band-pass).
    type: object
    default: {}
    additionalProperties: false
    properties:
      l_freq: {description: High-pass edge of the cleaned data, Hz., type: number, exclusiveMinimum: 0, default: 0.5}
      h_freq: {description: Low-pass edge of the cleaned data, Hz., type: number, exclusiveMinimum: 0, default: 50.0}
      resample_sfreq:
        description: Resample every run to this rate (Hz) first; null keeps the recorded rate (runs with different rates are then an error).
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      bad_channels:
        type: object
        default: {}
        additionalProperties: false
        properties:
          flat_ratio: {description: "Flat: 1–45 Hz SD below this fraction of the median channel's.", type: number, minimum: 0, maximum: 1, default: 0.05}
          z_threshold: {description: "Deviating: robust z of log SD above this.", type: number, exclusiveMinimum: 0, default: 4.0}
          n_neighbours: {description: Nearest electrodes for the correlation criterion., type: integer, minimum: 2, maximum: 20, default: 6}
          min_neighbour_corr: {description: "Uncorrelated: median neighbour correlation below this (and an outlier).", type: number, minimum: -1, maximum: 1, default: 0.3}
          max_bad_fraction: {description: At most this share of channels is marked bad (the most extreme)., type: number, minimum: 0, maximum: 0.9, default: 0.2}
      line_noise:
        description: CleanLine-style multitaper regression of the mains and its harmonics.
        type: object
        default: {}
        additionalProperties: false
        properties:
          window_s: {description: Sliding window, s (CleanLine default 4 s; hop half a window)., type: number, exclusiveMinimum: 0, default: 4.0}
          half_bandwidth: {description: DPSS time-half-bandwidth NW (4 → 2 Hz at 4 s)., type: number, minimum: 1, maximum: 10, default: 4.0}
          n_harmonics: {description: Mains harmonics removed (those below 0.95·Nyquist)., type: integer, minimum: 1, maximum: 10, default: 3}
      ica:
        type: object
        default: {}
        additionalProperties: false
        properties:
          l_freq: {description: High-pass of the ICA fit copy, Hz (ICLabel expects 1)., type: number, exclusiveMinimum: 0, default: 1.0}
          h_freq: {description: "Low-pass of the ICA fit copy, Hz (ICLabel expects 100; lowered to 0.45·sfreq where needed).", type: number, exclusiveMinimum: 0, default: 100.0}
          method: {description: "picard (extended, non-orthogonal = extended infomax, faster) or infomax (extended).", type: string, enum: [picard, infomax], default: picard}
          n_components: {description: Components to fit; null = the data rank., type: [integer, "null"], minimum: 2, default: 30}
          max_iter: {type: integer, minimum: 10, default: 500}
          max_fit_s: {description: At most this many seconds (spread over all runs) enter the fit (bounds memory)., type: number, exclusiveMinimum: 0, default: 2400}
          fit_sfreq: {description: Resample the fit copy to this rate when the data rate is higher (null keeps it)., type: [number, "null"], exclusiveMinimum: 0, default: 250.0}
          fit_max_samples: {description: "Decimate the fit copy to at most this many samples (picard's cost grows with samples; ~100 per component² is plenty).", type: integer, minimum: 1000, default: 120000}
          reject_classes:
            description: ICLabel classes whose components are removed.
            type: array
            items: {type: string, enum: [brain, muscle artifact, eye blink, heart beat, line noise, channel noise, other]}
            default: [eye blink, muscle artifact, heart beat]
          reject_threshold: {description: Remove a component when a reject class's probability exceeds this., type: number, minimum: 0, maximum: 1, default: 0.9}
  features:
    description: Cue-locked epochs and wavelet band features (the decoders' input; e2h.decode.features).
    type: object
    default: {}
    additionalProperties: false
    properties:
      tmin: {description: "Window start, s relative to the cue onset (the synthetic silent-speech window starts 0.5 s after the cue).", type: number, minimum: -5, maximum: 30, default: 0.5}
      tmax: {description: "Window end, s relative to the cue onset (0.5 + 1.5 s of silent speech).", type: number, minimum: -5, maximum: 30, default: 2.0}
      pad_s: {description: "Margin cut on each side of the window for the wavelet transform and dropped afterwards, s; null = 3 wavelet sds at fmin.", type: [number, "null"], minimum: 0, maximum: 10, default: null}
      n_bands: {description: "Number D of log-spaced wavelet centre frequencies (band tokens).", type: integer, minimum: 1, maximum: 128, default: 16}
      fmin: {description: "Lowest centre frequency, Hz.", type: number, exclusiveMinimum: 0, default: 4.0}
      fmax: {description: "Highest centre frequency, Hz (capped at 0.45 × the sampling rate).", type: number, exclusiveMinimum: 0, default: 45.0}
      n_cycles: {description: "Cycles per complex Morlet wavelet (time sd = n_cycles / (2π f)).", type: number, minimum: 1, maximum: 30, default: 5.0}
      n_time_bins: {description: "null: log power averaged over the window, X is (trials, channels, bands); an integer adds a pooled time axis of that many equal bins.", type: [integer, "null"], minimum: 1, maximum: 64, default: null}
      decim: {description: "Decimation factor before the transform; null = the largest keeping the rate ≥ 2.5 × fmax.", type: [integer, "null"], minimum: 1, maximum: 64, default: null}
      reject_ptp_uv: {description: "Drop trials whose window exceeds this peak-to-peak amplitude on any channel, µV; null keeps every trial.", type: [number, "null"], exclusiveMinimum: 0, default: null}
      wavelet: {description: "Morlet implementation: fft (FFT filter bank, the faster by measurement) or pywt (PyWavelets cwt).", type: string, enum: [fft, pywt], default: fft}
      covariance: {description: "Also store per-band wavelet covariances of the window (`cov`, trials × bands × channels × channels, packed upper triangles) for the Conformer's covariance tokeniser.", type: boolean, default: true}
      baseline:
        description: "Baseline window [start, end], s relative to the cue, whose band covariances (`rest_cov`) whiten the Conformer's input and seed its spatial filters (task vs rest); null = none (the training mean of the window whitens instead). Trials whose padded baseline leaves the recording are dropped."
        type: [array, "null"]
        items: {type: number, minimum: -30, maximum: 30}
        minItems: 2
        maxItems: 2
        default: [-1.0, 0.0]
      save_epochs: {description: "Also store the decimated cue-locked window as `epochs` (trials, channels, times) for EEGNet and CSP baselines.", type: boolean, default: true}
  decoder:
    description: Keyword decoders (Conformer and baselines), splits and training budgets (e2h.decode.train).
    type: object
    default: {}
    additionalProperties: false
    properties:
      decoders:
        description: "Decoders to run: conformer (α·CE + β·masked-band reconstruction), conformer_nossl (β = 0 ablation), conformer_power (the paper-literal per-channel log-power tokeniser, an ablation; not in the default list to keep the Quickstart within budget), eegnet, csp, fbcsp, wavelet_lda, mne_csp (MNE's own CSP + LDA motor-imagery recipe, a reference for real data), chance."
        type: array
        items: {type: string, enum: [conformer, conformer_nossl, conformer_power, eegnet, csp, fbcsp, wavelet_lda, mne_csp, chance]}
        minItems: 1
        uniqueItems: true
        default: [conformer, conformer_nossl, eegnet, csp, fbcsp, wavelet_lda, chance]
      split: {description: "auto = leave-one-session-out with ≥ 2 sessions, else stratified k-fold by trial; session; trial.", type: string, enum: [auto, session, trial], default: auto}
      n_folds: {description: "Folds of the stratified k-fold by trial (capped at the smallest class count).", type: integer, minimum: 2, maximum: 50, default: 5}
      val_fraction: {description: "Share of each fold's training trials held out (stratified) for early stopping.", type: number, minimum: 0, maximum: 0.5, default: 0.15}
      device: {description: "auto = CUDA when available, else CPU.", type: string, enum: [auto, cpu, cuda], default: auto}
      conformer:
        type: object
        default: {}
        additionalProperties: false
        properties:
          tokenizer:
            description: "covariance: the spatial encoder is n_filters spatial filters applied to each band's wavelet coefficients, token = their log power (from `cov`, whitened by the baseline); power: a convolution across channels of the per-channel log band power `X` (the paper's e ∈ R^{N×D}). conformer_power always uses power."
            type: string
            enum: [covariance, power]
            default: covariance
          n_filters: {description: "Spatial filters of the covariance tokeniser (shared across bands; seeded as filter_init says).", type: integer, minimum: 1, maximum: 512, default: 16}
          filter_init: {description: "Seeds of the covariance tokeniser's spatial filters, from the fold's training trials: task = eigenvectors of the whitened window covariance from both ends of its spectrum (power the task adds over the baseline, power it suppresses); class = one-vs-rest CSP directions of each class against all, in the whitened space, by |log eigenvalue|; mixed = half task, half class.", type: string, enum: [task, class, mixed], default: mixed}
          whitening_shrinkage: {description: "Ridge added to the whitening covariance, as a share of its mean eigenvalue.", type: number, minimum: 0, maximum: 1, default: 0.001}
          pooling: {description: "How band tokens reach the head: flatten (keeps which band is which) or mean.", type: string, enum: [flatten, mean], default: flatten}
          d_model: {description: "Token width (paper 512).", type: integer, minimum: 4, maximum: 4096, default: 512}
          n_heads: {description: "Attention heads (paper 8; must divide d_model).", type: integer, minimum: 1, maximum: 64, default: 8}
          ffn_dim: {description: "Feed-forward hidden width (paper 1024).", type: integer, minimum: 4, maximum: 16384, default: 1024}
          n_blocks: {description: "Conformer blocks (paper 2).", type: integer, minimum: 1, maximum: 24, default: 2}
          dropout: {type: number, minimum: 0, maximum: 0.9, default: 0.1}
          conv_kernel: {description: "Depthwise kernel over the band axis (odd; capped to the number of bands).", type: integer, minimum: 1, maximum: 63, default: 7}
          alpha: {description: "Weight of the cross-entropy term.", type: number, minimum: 0, default: 0.5}
          beta: {description: "Weight of the masked-band reconstruction term (0 switches it off).", type: number, minimum: 0, default: 0.5}
          mask_ratio: {description: "Share of band tokens masked per trial for reconstruction (at least one).", type: number, exclusiveMinimum: 0, maximum: 0.9, default: 0.25}
      eegnet:
        type: object
        default: {}
        additionalProperties: false
        properties:
          f1: {description: "Temporal filters.", type: integer, minimum: 1, maximum: 128, default: 8}
          depth: {description: "Spatial filters per temporal filter.", type: integer, minimum: 1, maximum: 16, default: 2}
          f2: {description: "Separable-convolution filters.", type: integer, minimum: 1, maximum: 256, default: 16}
          dropout: {type: number, minimum: 0, maximum: 0.9, default: 0.25}
      csp:
        type: object
        default: {}
        additionalProperties: false
        properties:
          band:
            description: "Band-pass of the CSP + LDA baseline, Hz."
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [8.0, 30.0]
          n_components: {description: "CSP spatial filters.", type: integer, minimum: 1, maximum: 64, default: 6}
          multiclass: {description: "More than 2 classes: ovr = one-vs-rest CSP per class (n_components per class; Ang et al. 2012), ajd = MNE's joint diagonalisation of all classes (slow for 24). Two classes always use mne.decoding.CSP.", type: string, enum: [ovr, ajd], default: ovr}
      mne_csp:
        description: "MNE's CSP + LDA motor-imagery recipe (mne.decoding.CSP, no regularisation, plain LDA): the reference on real motor imagery."
        type: object
        default: {}
        additionalProperties: false
        properties:
          band:
            description: "Band-pass before CSP, Hz (MNE's example: 7–30)."
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [7.0, 30.0]
          n_components: {description: "CSP spatial filters (MNE's example: 4).", type: integer, minimum: 1, maximum: 64, default: 4}
      fbcsp:
        type: object
        default: {}
        additionalProperties: false
        properties:
          bands:
            description: "Filter bank of the FBCSP + LDA baseline, Hz."
            type: array
            items:
              type: array
              items: {type: number, exclusiveMinimum: 0}
              minItems: 2
              maxItems: 2
            minItems: 1
            default: [[4.0, 8.0], [8.0, 13.0], [13.0, 20.0], [20.0, 30.0], [30.0, 45.0]]
          n_components: {description: "CSP spatial filters per band.", type: integer, minimum: 1, maximum: 64, default: 4}
          multiclass: {description: "More than 2 classes: ovr = one-vs-rest CSP per class (n_components per class; Ang et al. 2012), ajd = MNE's joint diagonalisation of all classes (slow for 24). Two classes always use mne.decoding.CSP.", type: string, enum: [ovr, ajd], default: ovr}
      train:
        description: Optimisation of the neural decoders (Conformer, EEGNet).
        type: object
        default: {}
        additionalProperties: false
        properties:
          lr: {description: "AdamW peak learning rate (paper 1e-4).", type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0e-4}
          weight_decay: {description: "AdamW weight decay (paper 0.05).", type: number, minimum: 0, maximum: 1, default: 0.05}
          warmup_steps: {description: "Linear warm-up steps (paper 500).", type: integer, minimum: 0, default: 500}
          final_lr: {description: "Learning rate reached by the linear decay at the last step (paper 1e-6).", type: number, minimum: 0, default: 1.0e-6}
          batch_size: {description: "Trials per batch (paper 256).", type: integer, minimum: 2, maximum: 65536, default: 256}
          min_batches_per_epoch: {description: "Smaller batches where the training trials would make fewer than this many (30 trials in batches of 32 would be one optimiser step per epoch); 1 = always batch_size.", type: integer, minimum: 1, maximum: 1000, default: 4}
          epochs: {description: "Maximum epochs (paper 100).", type: integer, minimum: 1, maximum: 10000, default: 100}
          patience: {description: "Early stopping: epochs without a lower validation loss.", type: integer, minimum: 1, maximum: 10000, default: 15}
          min_val_trials: {description: "Early stopping only on at least this many validation trials; a fold with fewer (a real recording of 45 trials has ~5) trains on them too, for `epochs` epochs. 0 = always stop early on the validation trials there are.", type: integer, minimum: 0, maximum: 100000, default: 20}
          ensemble: {description: "Neural decoders: networks per model, each trained apart from its own seed (seed + 7919 k), their class probabilities averaged; in every fold and in the final model. 1 = one network (the paper's). Costs that many times the training and decoding time.", type: integer, minimum: 1, maximum: 100, default: 1}

  tracking:
    type: object
    default: {}
    additionalProperties: false
    properties:
      uri:
        description: MLflow tracking URI; null → sqlite:///<results_dir>/mlflow.db. MLFLOW_TRACKING_URI wins.
        type: [string, "null"]
        default: null
      experiment: {description: MLflow experiment name., type: string, minLength: 1, default: e2h}
      artifact_root:
        description: Artefact location of a new experiment; null → <results_dir>/mlartifacts.
        type: [string, "null"]
        default: null
      deferred:
        description: "A snakemake job writes its run to a journal beside the store (<db>.journal/) and the invocation's end writes them all to MLflow in one process: saves each job ~3.5 CPU s of MLflow import and store opening. false: every job logs its run itself when it ends (runs appear while the workflow runs)."
        type: boolean
        default: true

  report:
    type: object
    default: {}
    additionalProperties: false
    properties:
      psd_fmax:
        description: Upper frequency of report PSD plots, Hz (capped at Nyquist).
        type: number
        exclusiveMinimum: 0
        default: 120.0
      epoch_tmax:
        description: End of the cue-locked epochs in the dataset report, s after the cue.
        type: number
        exclusiveMinimum: 0
        default: 2.0

  motion:
    description: Human motion sources, the synthetic keyword motion library and retargeting.
    type: object
    default: {}
    additionalProperties: false
    properties:
      model:
        description: >
          The tokenizer, LM and judge: release (the models committed under resources/motion/,
          trained by the pipeline on the mixed motion-capture + synthetic library; installed into
          results/motion/model/ and re-evaluated in the DAG, no training, no data needed) or train
          (trained in the DAG on this run's library at the preset's budget).
        type: string
        enum: [release, train]
        default: release
      release_dir:
        description: Folder of the motion release (tokenizer/lm/judge .pt + .json, manifest.json); null → resources/motion of the repository.
        type: [string, "null"]
        default: null
      source:
        description: >
          Where human clips come from: the built-in synthetic library (written as AMASS npz under
          resources_dir/synth_motion), an AMASS subset (amass_root + amass_keywords) or a BVH
          folder (bvh_root + bvh_index).
        type: string
        enum: [synthetic, amass, bvh]
        default: synthetic
      sources:
        description: >
          The motion library's sources (e2h.motion.sources): a list of the synthetic generator
          ({kind: synthetic}) and any number of BVH folders / AMASS roots, each with an index TSV
          (file, keyword; or content mapped to keywords by content_keywords; style). Recorded
          clips are used for every keyword they have; the synthetic generator, where listed,
          fills only the keywords without recorded clips. null → the one source of
          motion.source and its amass_* / bvh_* keys. results/motion/library_summary.tsv lists
          per keyword its recorded and synthetic clips.
        type: [array, "null"]
        default: null
        items:
          type: object
          additionalProperties: false
          properties:
            kind:
              description: synthetic (the procedural library), bvh (a BVH folder) or amass (AMASS npz files).
              type: string
              enum: [synthetic, bvh, amass]
              default: bvh
            name:
              description: "The source's name in the clips' provenance and names (bvh/amass clips are <name>_<file stem>); null → synthetic, or the root folder's name."
              type: [string, "null"]
              default: null
            root:
              description: Folder of the source's files (bvh, amass).
              type: [string, "null"]
              default: null
            index:
              description: "TSV with a file column (relative to root) and the keyword (or content) column; null → <root>/INDEX.tsv (amass without one → globs). Rows without a keyword are not used."
              type: [string, "null"]
              default: null
            keyword_column: {description: Index column holding a clip's motion keyword., type: string, default: keyword}
            content_column: {description: Index column holding a clip's content (what the take shows; Bandai's walk, dash, bye ...)., type: string, default: content}
            content_keywords:
              description: "Content → motion keyword (e.g. {dash: running, bye: waving}); when given it replaces the keyword column and contents it does not name are not used."
              type: object
              additionalProperties: {type: string}
              default: {}
            style_column: {description: Index column holding a clip's style (provenance; e.g. Bandai's 15 styles)., type: string, default: style}
            globs:
              description: "amass without an index: keyword → file glob(s) relative to root, like motion.amass_keywords."
              type: object
              additionalProperties:
                oneOf:
                  - {type: string}
                  - {type: array, items: {type: string}, minItems: 1}
              default: {}
            convention: {description: BVH joint naming convention (as motion.bvh_convention)., type: string, enum: [auto, cmu, bandai, mixamo, deepmimic], default: auto}
            joint_map:
              description: BVH joint name → SMPL joint name; overrides convention.
              type: [object, "null"]
              additionalProperties: {type: string}
              default: null
            stature_m: {description: Stature the BVH bodies are scaled to (as motion.bvh_stature_m)., type: number, minimum: 0.5, maximum: 2.5, default: 1.55}
            up_axis: {description: Up axis of the BVH files., type: string, enum: [y, z], default: y}
            held_out:
              description: >
                The split by take: all (every clip is held out, e.g. the 7 CMU clips), none (every
                clip trains) or a list of values of the held_out_by column whose clips are held out
                (e.g. Bandai styles); held-out clips are never trained on. null → the clips are split
                by motion.features.library_train_fraction.
              oneOf:
                - {type: "null"}
                - {type: string, enum: [all, none]}
                - {type: array, items: {type: string}}
              default: null
            held_out_by: {description: Index column whose values held_out lists (style, file, content ...)., type: string, default: style}
            licence: {description: "The data's licence, recorded in a motion release's manifest (e.g. CC BY-NC 4.0); null → see the source's LICENSE / SOURCE.md.", type: [string, "null"], default: null}
      keywords:
        description: >
          Only clips of these keywords (AMASS/BVH sources; the synthetic library uses
          synth.keywords). null keeps all.
        type: [array, "null"]
        items: {type: string}
        default: null
      smpl_model_dir:
        description: >
          Folder with the user's SMPL model files (smplx layout, e.g. smpl/SMPL_NEUTRAL.pkl) for
          shape-accurate joints from AMASS betas; null uses the built-in neutral skeleton.
          Never downloaded.
        type: [string, "null"]
        default: null
      amass_root:
        description: Root folder of an AMASS subset (npz files with poses, trans, betas, gender, mocap_framerate).
        type: [string, "null"]
        default: null
      amass_keywords:
        description: "Keyword → file glob (or list of globs) relative to amass_root, e.g. {walking: CMU/*/*walk*_poses.npz}."
        type: object
        additionalProperties:
          oneOf:
            - {type: string}
            - {type: array, items: {type: string}, minItems: 1}
        default: {}
      bvh_root:
        description: Folder of BVH clips (any skeleton; CMU by default joint map).
        type: [string, "null"]
        default: null
      bvh_index:
        description: TSV with columns file, keyword (like INDEX.tsv); null → <bvh_root>/INDEX.tsv.
        type: [string, "null"]
        default: null
      bvh_convention:
        description: >
          Joint naming convention of the BVH files: auto (chosen per file from its joint names),
          cmu (Hips, LHipJoint, LeftUpLeg, ..., Neck1), bandai (joint_Root, Hips, UpperLeg_L,
          ...), mixamo (mixamorig:Hips, mixamorig:LeftUpLeg, ...; any namespace prefix) or
          deepmimic (root, chest, left_hip, ..., left_toe: DeepMimic motion files converted by
          tools/deepmimic_to_bvh.py); e2h.motion.conventions. A file matching none stops naming the joints it lacks.
        type: string
        enum: [auto, cmu, bandai, mixamo, deepmimic]
        default: auto
      bvh_joint_map:
        description: BVH joint name → SMPL joint name; overrides bvh_convention; null uses the convention's map.
        type: [object, "null"]
        additionalProperties: {type: string}
        default: null
      bvh_stature_m:
        description: >
          Stature (sole to the head End Site) the BVH rest skeleton is taken to have, m; the file's
          length unit is inferred from it and the skeleton's rest stature in file units.
        type: number
        minimum: 0.5
        maximum: 2.5
        default: 1.55
      bvh_up_axis:
        description: Up axis of the BVH files (y is turned z-up).
        type: string
        enum: [y, z]
        default: y
      batch_size:
        description: >
          Clips per import_motion / retarget job (fewer, fatter jobs: start-up and imports are
          paid once per batch; one MLflow run per clip either way).
        type: integer
        minimum: 1
        maximum: 10000
        default: 16
      synth:
        description: The synthetic keyword motion library (the embedded default source).
        type: object
        default: {}
        additionalProperties: false
        properties:
          keywords:
            description: Keywords to synthesise; null → the motions of every vocabulary word (vocabulary.motion).
            type: [array, "null"]
            items: {type: string}
            default: null
          variations_per_keyword:
            description: Clips per keyword (speed, amplitude, style, mirror, duration vary).
            type: integer
            minimum: 1
            maximum: 50
            default: 2
          duration_s:
            description: Nominal clip duration, s (each clip varies it by ±10 %).
            type: number
            minimum: 0.5
            maximum: 60
            default: 3.0
      retarget:
        description: Human → robot retargeting (see e2h.motion.retarget).
        type: object
        default: {}
        additionalProperties: false
        properties:
          ik_iterations: {description: IK iterations per frame (warm-started from the previous frame)., type: integer, minimum: 1, maximum: 100, default: 4}
          first_frame_iterations: {description: IK iterations for the first frame (from the default pose)., type: integer, minimum: 1, maximum: 500, default: 60}
          damping: {description: Levenberg-Marquardt damping of the least-squares step., type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0e-4}
          position_weight: {description: Weight of the keypoint position tasks (per m)., type: number, exclusiveMinimum: 0, default: 1.0}
          orientation_weight: {description: Weight of the root (torso) orientation task (per rad)., type: number, minimum: 0, default: 0.3}
          posture_weight: {description: Weak pull of the joints towards the robot's default pose (per rad)., type: number, minimum: 0, default: 1.0e-3}
          tolerance_m: {description: Stop iterating a frame when the largest step is below this., type: number, exclusiveMinimum: 0, default: 1.0e-4}
          velocity_limit_scale: {description: Fraction of the joint velocity limits the IK may use., type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0}
          smoothing_sigma_frames: {description: Gaussian smoothing of joint angles and root, frames (0 = off)., type: number, minimum: 0, maximum: 10, default: 1.0}
          contact_height_m: {description: A foot may be in contact when its sole is below this height (scaled human)., type: number, exclusiveMinimum: 0, maximum: 0.3, default: 0.05}
          contact_speed_mps: {description: and its horizontal speed is below this (m/s)., type: number, exclusiveMinimum: 0, maximum: 5, default: 0.5}
          foot_lock: {description: Hold planted feet still (the contact segment's mean position)., type: boolean, default: true}
          ground_correction: {description: Shift the root so planted feet touch the floor and nothing goes below it., type: boolean, default: true}
          figure_frames: {description: Frames shown in each human/robot figure strip., type: integer, minimum: 1, maximum: 20, default: 6}
      features:
        description: Training data of the motion generation models (tokenizer, LM, judge; see e2h.motion.generate).
        type: object
        default: {}
        additionalProperties: false
        properties:
          train_variations_per_keyword: {description: Synthetic training clips per keyword drawn for the generation models (their own seed stream; never the library's clips)., type: integer, minimum: 0, maximum: 500, default: 12}
          library_train_fraction: {description: "Fraction of each keyword's library clips (e.g. AMASS/BVH) added to training, for clips whose source has no held_out split (motion.sources[].held_out decides the others, by take); the rest are the held-out evaluation set.", type: number, minimum: 0, maximum: 0.95, default: 0.0}
          max_clip_s: {description: Library training clips longer than this are cut into equal consecutive segments (seconds)., type: number, minimum: 1, maximum: 600, default: 10.0}
          max_still_s: {description: 'Recorded training clips keep at most this many seconds of stillness at each end (a frame is still when no joint moves faster than 0.15 m/s), before they are cut into segments: takes that open with the actor standing (Bandai''s dance: 8.8 s) otherwise teach the generator to stand still. null = keep the clips whole. Held-out clips are never trimmed.', type: [number, 'null'], minimum: 0, default: null}
          generator_synthetic: {description: "Which synthetic training clips the tokenizer and the LM learn from: fill (only for keywords without recorded training clips, so the generator learns recorded motion where there is some) or all. The judge learns from every training clip.", type: string, enum: [fill, all], default: fill}
      tokenizer:
        description: The VQ-VAE motion tokenizer (1-D conv, x4 temporal down-sampling, EMA codebook; e2h.motion.generate.tokenizer).
        type: object
        default: {}
        additionalProperties: false
        properties:
          width: {description: Channels of the encoder/decoder convolutions., type: integer, minimum: 8, maximum: 2048, default: 64}
          code_dim: {description: Dimension of each codebook vector., type: integer, minimum: 4, maximum: 2048, default: 64}
          n_codes: {description: Codebook size (motion tokens)., type: integer, minimum: 4, maximum: 8192, default: 128}
          depth: {description: Dilated residual blocks per resolution., type: integer, minimum: 1, maximum: 6, default: 2}
          steps: {description: Training steps., type: integer, minimum: 1, maximum: 1000000, default: 800}
          batch_size: {description: Windows per step., type: integer, minimum: 1, maximum: 4096, default: 32}
          window: {description: Frames per training window (multiple of 4; shortened to the shortest clip)., type: integer, minimum: 8, maximum: 1024, multipleOf: 4, default: 64}
          lr: {description: AdamW learning rate (warm-up then cosine decay)., type: number, exclusiveMinimum: 0, maximum: 1, default: 2.0e-3}
          beta: {description: Commitment loss weight., type: number, minimum: 0, maximum: 10, default: 0.02}
          vel_weight: {description: Weight of the velocity (frame difference) reconstruction loss., type: number, minimum: 0, maximum: 10, default: 0.5}
          ema_decay: {description: EMA decay of the codebook updates., type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.99}
          root_weight: {description: Loss weight of the 4 root channels (yaw rate, planar velocity, height) relative to the others; their errors integrate into drift., type: number, minimum: 0, maximum: 100, default: 1.0}
          rotation_weight: {description: Loss weight of the 6-D rotation channels (the inverse to joints does not use them)., type: number, minimum: 0, maximum: 100, default: 1.0}
          position_weight: {description: Weight of the joint-position loss (L1 in metres of the joints rebuilt from each window's features, root integrated; 0 = off)., type: number, minimum: 0, maximum: 1000, default: 0.0}
          sampling_power: {description: "How training windows are drawn: a keyword with probability proportional to its training frames to this power, then a clip of it by length. 0 = every keyword equally often (a keyword with 60 recorded takes as often as one with 8 synthetic clips); 1 = every frame equally often (measured at the release budget: fits recorded training clips better, unseen recorded styles no better; the release and presets use 0, docs/motion.md).", type: number, minimum: 0, maximum: 1, default: 0.0}
          body: {description: "The body the tokenizer's features are computed on: recorded (each clip's own bone lengths) or smpl (every clip given the neutral SMPL body's bone lengths, bone directions kept, hands along the forearm, the pelvis path scaled by the leg-length ratio: HumanML3D's uniform skeleton; generated motion is on the SMPL body either way). Reconstruction errors are measured on each clip's own body in both cases.", type: string, enum: [recorded, smpl], default: recorded}
          mirror: {description: "Train on every generator clip and its left-right mirror image too (reflected, left and right joints swapped; same keyword; the feature normaliser fitted on both): a wave with the other hand, a kick with the other leg. Off: the clips as they are (on the mixed motion-capture library mirroring left the unseen styles' error unchanged, docs/motion.md; the release and presets keep it off).", type: boolean, default: false}
      lm:
        description: The decoder-only transformer over text + motion tokens (e2h.motion.generate.lm).
        type: object
        default: {}
        additionalProperties: false
        properties:
          d_model: {description: Transformer width., type: integer, minimum: 8, maximum: 4096, default: 128}
          n_heads: {description: Attention heads (must divide d_model)., type: integer, minimum: 1, maximum: 64, default: 4}
          n_layers: {description: Transformer layers., type: integer, minimum: 1, maximum: 48, default: 3}
          ffn_dim: {description: Feed-forward width., type: integer, minimum: 8, maximum: 16384, default: 256}
          max_len: {description: Longest token sequence (prompt + motion codes + end token)., type: integer, minimum: 16, maximum: 2048, default: 96}
          dropout: {description: Dropout., type: number, minimum: 0, maximum: 0.9, default: 0.1}
          steps: {description: Training steps., type: integer, minimum: 1, maximum: 1000000, default: 800}
          batch_size: {description: Sequences per step., type: integer, minimum: 1, maximum: 4096, default: 32}
          lr: {description: AdamW learning rate (warm-up then cosine decay)., type: number, exclusiveMinimum: 0, maximum: 1, default: 1.0e-3}
      judge:
        description: The motion judge (encoder + keyword classifier on library clips only; e2h.motion.judge).
        type: object
        default: {}
        additionalProperties: false
        properties:
          width: {description: Channels of the judge's convolutions., type: integer, minimum: 8, maximum: 2048, default: 96}
          embed_dim: {description: Embedding dimension (FID, diversity, multimodality, R-precision)., type: integer, minimum: 4, maximum: 1024, default: 32}
          n_layers: {description: Convolution layers., type: integer, minimum: 1, maximum: 12, default: 3}
          steps: {description: Training steps., type: integer, minimum: 1, maximum: 1000000, default: 600}
          batch_size: {description: Crops per step., type: integer, minimum: 1, maximum: 4096, default: 32}
          lr: {description: AdamW learning rate (cosine decay)., type: number, exclusiveMinimum: 0, maximum: 1, default: 2.0e-3}
          augment_copies: {description: 'Augmented copies of each training clip (travel speed x0.7-4, path curvature +-0.8 rad/s, torso shape; e2h.motion.judge.augment.augment_points); 0 = off.', type: integer, minimum: 0, maximum: 50, default: 0}
          mirror: {description: 'Also train on the left-right mirror image of every training clip and augmented copy (a kick with the other leg, a wave with the other hand; e2h.motion.judge.augment.mirror_points).', type: boolean, default: false}
          group_dropout: {description: 'Chance that a feature group of a training crop (one limb edge''s direction and rate, the root channels, the feet heights; e2h.motion.judge.features.feature_groups) is set to its training mean, so the judge does not lean on one cue; 0 = off.', type: number, minimum: 0, exclusiveMaximum: 1, default: 0.0}
          ensemble: {description: 'Judge members trained with seeds seed, seed + 1, ...; the judge averages their keyword probabilities and puts their embeddings side by side (R-precision, FID). 1 = one network (the judge as before).', type: integer, minimum: 1, default: 1}
      generate:
        description: Sampling of generated clips (results/motion/generated/{keyword}_{k}.npz).
        type: object
        default: {}
        additionalProperties: false
        properties:
          clips_per_keyword: {description: Generated clips per keyword (K)., type: integer, minimum: 1, maximum: 100, default: 2}
          temperature: {description: Sampling temperature (0 = greedy)., type: number, minimum: 0, maximum: 10, default: 1.0}
          top_k: {description: Sample among the k most likely tokens (0 = all)., type: integer, minimum: 0, maximum: 8192, default: 20}
          min_tokens: {description: Fewest motion tokens before the end token may be drawn (4 frames each)., type: integer, minimum: 1, maximum: 512, default: 4}
          max_tokens: {description: Most motion tokens (length cap; 4 frames each, also capped by lm.max_len)., type: integer, minimum: 1, maximum: 2048, default: 60}
  robot:
    description: >
      The robot that motion is retargeted to. All null → the built-in Tien Kung Lite
      (src/e2h/robot/assets/tienkung_lite.xml). Another robot plugs in with mjcf + joints +
      keypoints + sole_sites (+ hip_sites).
    type: object
    default: {}
    additionalProperties: false
    properties:
      name: {description: Robot label written into robot clips; null → tienkung_lite or the MJCF file stem., type: [string, "null"], default: null}
      mjcf: {description: Path to the robot MJCF (floating base first); null → the Tien Kung Lite., type: [string, "null"], default: null}
      scene: {description: MJCF with a floor for simulation/rendering; null → mjcf (Tien Kung → its scene file)., type: [string, "null"], default: null}
      root_body: {description: The floating-base body; null → pelvis., type: [string, "null"], default: null}
      joints:
        description: Actuated hinge joints in output order (qpos[:, 7:]); null → the Tien Kung's 20.
        type: [array, "null"]
        items: {type: string}
        default: null
      keypoints:
        description: >
          SMPL joint → MJCF site tracked by the IK. Needs pelvis, {left,right}_{knee,ankle,foot,
          shoulder,elbow,wrist}. null → the Tien Kung's kp_* sites.
        type: [object, "null"]
        additionalProperties: {type: string}
        default: null
      hip_sites:
        description: '{left: site, right: site} at the hip joint centres (anchor the leg chains); null → kp_left_hip, kp_right_hip.'
        type: [object, "null"]
        additionalProperties: {type: string}
        default: null
      sole_sites:
        description: '{left: [sites], right: [sites]} foot-sole corners (ground contact); null → the Tien Kung sole_* sites.'
        type: [object, "null"]
        additionalProperties: {type: array, items: {type: string}, minItems: 1}
        default: null
      default_pose:
        description: Joint angles (rad, joints order) of the nominal stand; null → the Tien Kung stand (knees 0.5 rad).
        type: [array, "null"]
        items: {type: number}
        default: null

  control:
    description: >
      Whole-body control (src/e2h/control): the Tien Kung MuJoCo env, rewards, AMP on SB3 PPO,
      dynamically feasible references, the physics check (contact-wrench QP), evaluation and rendering.
    type: object
    default: {}
    additionalProperties: false
    properties:
      policy:
        description: >
          release (default) → the DAG re-evaluates and renders the release checkpoints in
          release_dir/{policy}/ (policy.zip + obs_norm.npz + manifest.json, trained by the `full`
          preset), refused when their robot or observation spec does not match this config;
          train → it trains the policies itself with PPO + AMP from scratch (rule train_policy,
          the preset's budget); distill → it distils them from the trajectory optimiser
          (rule distill_policy: behaviour cloning, DAgger, PPO + AMP fine-tuning, control.distill;
          needs the optimiser on the training clips, control.optimiser.clips train or all).
        type: string
        enum: [train, distill, release]
        default: release
      controller:
        description: >
          What executes the generated clips in the closed loop (rule execute_motions): the
          control policy (policy, default), the trajectory optimiser (optimiser: offline, about
          5 CPU s per clip-second at the default optimiser settings, so far slower than real
          time; the closed loop then measures what an ideal model-based controller reaches), or
          the open-loop replay (open_loop), or the whole-body controller (wbc: inverse
          dynamics with contact forces, balance first, faster than real time; control.wbc).
          The executions table and the run name it.
        type: string
        enum: [policy, optimiser, open_loop, wbc]
        default: policy
      release_dir: {description: "Folder of release checkpoints; null → resources/policies of the repository (the committed releases, whatever the run's working directory).", type: [string, "null"], default: null}
      keywords:
        description: Motion keywords the policies execute; null → the motions of vocabulary.subset6 (vocabulary.motion).
        type: [array, "null"]
        items: {type: string}
        default: null
      per_keyword: {description: "One policy per keyword (true) or one policy \"multi\" for all keywords (false).", type: boolean, default: false}
      train_variations:
        description: Clip variations ({keyword}_{k:02d}) the policies train on.
        type: array
        items: {type: integer, minimum: 0}
        default: [0]
      eval_variations:
        description: Clip variations they are evaluated on (never trained on); none present → the training clips, marked seen.
        type: array
        items: {type: integer, minimum: 0}
        default: [1]
      env:
        type: object
        default: {}
        additionalProperties: false
        properties:
          sim_dt: {description: "MuJoCo time step, s.", type: number, exclusiveMinimum: 0, maximum: 0.02, default: 0.005}
          decimation: {description: "Physics steps per policy step (policy rate 1/(sim_dt·decimation)).", type: integer, minimum: 1, default: 4}
          action_mode: {description: "residual (PD targets = next reference frame + action_scale·a) or absolute (joint range mapped to [-1, 1]).", type: string, enum: [residual, absolute], default: residual}
          action_scale: {description: "Residual target range per unit action, rad.", type: number, exclusiveMinimum: 0, default: 0.25}
          ref_horizon:
            description: Offsets (policy steps) of the reference frames in the observation.
            type: array
            items: {type: integer, minimum: 0}
            minItems: 1
            default: [1, 2, 5]
          velocity_window: {description: "Policy steps averaged for the average root velocity observation.", type: integer, minimum: 1, default: 10}
          fall_height_m: {description: "Fall when the root is below this height, m.", type: number, default: 0.55}
          max_tilt_deg: {description: "Fall when the root tilts past this angle, degrees.", type: number, exclusiveMinimum: 0, default: 60.0}
          max_root_error_m: {description: "Fall (early termination) when the root is this far from the reference root, m.", type: number, exclusiveMinimum: 0, default: 0.6}
          max_episode_s: {description: "Truncate episodes after this many seconds.", type: number, exclusiveMinimum: 0, default: 10.0}
          init_noise: {description: "Std of the joint position/velocity noise at reset (rad, rad/s).", type: number, minimum: 0, default: 0.02}
          min_remaining_s: {description: "Reference-state initialisation leaves at least this much clip, s.", type: number, minimum: 0, default: 0.5}
          random_start: {description: "Reference-state initialisation from random frames (training); false → frame 0.", type: boolean, default: true}
      rewards:
        type: object
        default: {}
        additionalProperties: false
        properties:
          weights:
            description: Weight of each reward term (joint_pos, joint_vel, keypoints, root, action_rate, joint_vel_reg, joint_acc, torque).
            type: object
            additionalProperties: {type: number}
            default: {joint_pos: 0.30, joint_vel: 0.05, keypoints: 0.20, root: 0.15, action_rate: 0.05, joint_vel_reg: 0.02, joint_acc: 0.02, torque: 0.02}
          scales:
            description: k of each term exp(-k·error) (see src/e2h/control/rewards.py).
            type: object
            additionalProperties: {type: number, minimum: 0}
            default: {joint_pos: 2.0, joint_vel: 0.02, keypoints: 10.0, root: 10.0, action_rate: 0.5, joint_vel_reg: 0.005, joint_acc: 1.0e-5, torque: 0.5}
      amp:
        type: object
        default: {}
        additionalProperties: false
        properties:
          enabled: {description: "Add the AMP style reward (else plain PPO on the task reward).", type: boolean, default: true}
          style_weight: {description: "Weight of max(0, 1 − ¼(D − 1)²) added to the task reward.", type: number, minimum: 0, default: 0.3}
          hidden:
            description: Discriminator hidden layer widths.
            type: array
            items: {type: integer, minimum: 1}
            default: [256, 256]
          learning_rate: {description: "Discriminator Adam learning rate.", type: number, exclusiveMinimum: 0, default: 1.0e-4}
          weight_decay: {description: "Discriminator weight decay.", type: number, minimum: 0, default: 1.0e-4}
          grad_penalty: {description: "λ_GP of the gradient penalty on expert samples.", type: number, minimum: 0, default: 5.0}
          replay_size: {description: "Capacity of the policy-transition replay buffer.", type: integer, minimum: 1, default: 100000}
          batch_size: {description: "Discriminator minibatch size.", type: integer, minimum: 1, default: 512}
          epochs: {description: "Discriminator passes per rollout (in minibatches of the rollout's size).", type: integer, minimum: 0, default: 2}
      ppo:
        type: object
        default: {}
        additionalProperties: false
        properties:
          total_timesteps: {description: "Environment steps of training (the compute budget).", type: integer, minimum: 1, default: 20000}
          n_envs: {description: "Parallel envs.", type: integer, minimum: 1, default: 2}
          vec_env: {description: "dummy (one process) or subproc (one process per env).", type: string, enum: [dummy, subproc], default: dummy}
          n_steps: {description: "Rollout steps per env and update.", type: integer, minimum: 2, default: 512}
          batch_size: {description: "PPO minibatch size.", type: integer, minimum: 2, default: 256}
          n_epochs: {description: "PPO epochs per update.", type: integer, minimum: 1, default: 5}
          learning_rate: {description: "PPO learning rate.", type: number, exclusiveMinimum: 0, default: 3.0e-4}
          gamma: {description: "Discount.", type: number, minimum: 0, maximum: 1, default: 0.95}
          gae_lambda: {description: "GAE λ.", type: number, minimum: 0, maximum: 1, default: 0.95}
          clip_range: {description: "PPO clip range.", type: number, exclusiveMinimum: 0, default: 0.2}
          ent_coef: {description: "Entropy coefficient.", type: number, minimum: 0, default: 0.0}
          net_arch:
            description: Hidden widths of the policy and value MLPs.
            type: array
            items: {type: integer, minimum: 1}
            default: [256, 256]
          log_std_init: {description: "Initial log std of the Gaussian policy.", type: number, default: -1.5}
          normalize_obs: {description: "Standardise the policy's observations with running statistics (SB3 VecNormalize, observations only, clipped to ±10); saved beside the policy as obs_norm.npz and applied at evaluation.", type: boolean, default: true}
          checkpoint_every: {description: "Write {policy}/checkpoint/ (policy, obs statistics, discriminator, curve) every this many env steps; 0 → never.", type: integer, minimum: 0, default: 0}
          max_wall_s: {description: "Stop training after this many wall-clock seconds (the summary records it); null → no limit.", type: [number, "null"], exclusiveMinimum: 0, default: null}
          resume: {description: "train_policy continues from {policy}/checkpoint/ when one is there (a run that was stopped); total_timesteps counts the whole run.", type: boolean, default: false}
      randomization:
        description: Sim-to-real hygiene (on in the paper preset).
        type: object
        default: {}
        additionalProperties: false
        properties:
          enabled: {description: "Randomise during training.", type: boolean, default: false}
          friction: {description: "Friction scale range.", type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, default: [0.7, 1.3]}
          mass_scale: {description: "Link mass (and inertia) scale range.", type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, default: [0.9, 1.1]}
          motor_strength: {description: "Effort-limit scale range.", type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, default: [0.9, 1.1]}
          kp_scale: {description: "PD gain scale range.", type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, default: [0.9, 1.1]}
          obs_noise: {description: "Gaussian observation noise std.", type: number, minimum: 0, default: 0.01}
          push_interval_s: {description: "Seconds between pushes (0 → none).", type: number, minimum: 0, default: 4.0}
          push_velocity: {description: "Max horizontal root velocity kick of a push, m/s.", type: number, minimum: 0, default: 0.3}
      feasibility:
        description: PD tracking with an annealed root assist and iterative learning control (see src/e2h/control/feasibility.py).
        type: object
        default: {}
        additionalProperties: false
        properties:
          passes: {description: "Passes; the root assist scale falls linearly from 1 to 0 over them.", type: integer, minimum: 1, default: 4}
          root_kp: {description: "Root assist position gain, N/m.", type: number, minimum: 0, default: 2000.0}
          root_kd: {description: "Root assist velocity gain, N·s/m.", type: number, minimum: 0, default: 200.0}
          rot_kp: {description: "Root assist orientation gain, N·m/rad.", type: number, minimum: 0, default: 400.0}
          rot_kd: {description: "Root assist angular velocity gain, N·m·s/rad.", type: number, minimum: 0, default: 40.0}
          ilc_gain: {description: "Joint target correction per pass (fraction of the tracking error).", type: number, minimum: 0, default: 0.5}
          fall_margin_s: {description: "Frames this long before a fall are dropped from the expert data, s.", type: number, minimum: 0, default: 0.3}
      physics_check:
        type: object
        default: {}
        additionalProperties: false
        properties:
          friction: {description: "Friction coefficient of the contact QP's friction pyramids (the MJCF's feet have 1.2; lower is conservative).", type: number, exclusiveMinimum: 0, default: 1.0}
          window_s: {description: "Span of the Savitzky-Golay fit the velocities and accelerations come from, s (at least polyorder + 2 frames at the clip's rate).", type: number, exclusiveMinimum: 0, default: 0.15}
          polyorder: {description: "Polynomial order of that fit.", type: integer, minimum: 2, maximum: 6, default: 3}
          max_torque_ratio: {description: "A feasible clip's largest |joint torque| / effort limit.", type: number, exclusiveMinimum: 0, default: 1.0}
          max_velocity_ratio: {description: "A feasible clip's largest |joint speed| / velocity limit.", type: number, exclusiveMinimum: 0, default: 1.0}
          max_residual_over_weight: {description: "A frame is unsupported when the base wrench the contacts cannot supply (force / body weight and moment / (body weight x 1 m) as one vector) is longer than this.", type: number, exclusiveMinimum: 0, default: 0.03}
          max_unsupported_frac: {description: "A feasible clip's largest share of unsupported frames.", type: number, minimum: 0, maximum: 1, default: 0.05}
          max_penetration_cm: {description: "A feasible clip's deepest sole corner below the floor, cm.", type: number, minimum: 0, default: 2.0}
          max_float_cm: {description: "A feasible clip's mean height of the lowest sole corner of feet labelled in contact, cm.", type: number, minimum: 0, default: 2.0}
          max_skate_cm_s: {description: "A feasible clip's mean horizontal speed of feet labelled in contact in consecutive frames, cm/s.", type: number, minimum: 0, default: 5.0}
      repair:
        description: "Reference repair (src/e2h/control/repair.py): contact cleanup, a pelvis consistent with the feet, time scaling."
        type: object
        default: {}
        additionalProperties: false
        properties:
          min_flight_s: {description: "Flight gaps in the contact labels shorter than this are closed (label noise, not jumps), s.", type: number, minimum: 0, default: 0.1}
          pelvis_smoothing_s: {description: "Gaussian low-pass (sigma, s) of the pelvis's horizontal path, tried when the base wrench is unsupported.", type: number, exclusiveMinimum: 0, default: 0.2}
          pelvis_passes: {description: "Passes of the centre-of-mass (cart-table) correction.", type: integer, minimum: 0, default: 3}
          zmp_margin_m: {description: "How far inside the support polygon the corrected ZMP is put, m.", type: number, minimum: 0, default: 0.02}
          max_shift_m: {description: "Largest centre-of-mass shift of one pass, m.", type: number, exclusiveMinimum: 0, default: 0.1}
          smoothing: {description: "Weight of the smoothness of the pelvis shift (second differences).", type: number, minimum: 0, default: 0.05}
          time_scales: {description: "Slow-down factors tried, smallest first, where torque or speed limits are exceeded.", type: array, items: {type: number, minimum: 1.0}, default: [1.25, 1.5, 2.0]}
      wbc:
        description: "The whole-body controller (src/e2h/control/wbc.py): per control step one bounded least-squares problem over the accelerations and the sole-corner friction-pyramid forces of the feet on the floor (base dynamics, no slip, centre of mass inside the support, tracking, effort), turned into servo targets. Runs on the nominal model, faster than real time; no stepping."
        type: object
        default: {}
        additionalProperties: false
        properties:
          root_position_gain: {description: "PD gain of the root position's desired acceleration, 1/s^2 (critically damped).", type: number, minimum: 0, default: 50.0}
          root_orientation_gain: {description: "PD gain of the root orientation's desired angular acceleration, 1/s^2.", type: number, minimum: 0, default: 100.0}
          joint_gain: {description: "PD gain of the joints' desired accelerations, 1/s^2.", type: number, minimum: 0, default: 100.0}
          com_gain: {description: "PD gain of the centre of mass towards the reference's, projected inside the support, 1/s^2.", type: number, minimum: 0, default: 50.0}
          support_margin_m: {description: "How far inside the support polygon the centre-of-mass target is kept, m.", type: number, minimum: 0, default: 0.02}
          dynamics_weight: {description: "Weight of the floating base's Newton-Euler rows (per body weight).", type: number, exclusiveMinimum: 0, default: 1000.0}
          contact_weight: {description: "Weight of the no-slip rows of the stance sole corners.", type: number, minimum: 0, default: 30.0}
          contact_damping: {description: "Damping of the stance corners' velocity in the no-slip rows, 1/s.", type: number, minimum: 0, default: 20.0}
          landing_gain: {description: "Gain that brings a reference-stance foot in the air down flat, 1/s^2.", type: number, minimum: 0, default: 100.0}
          landing_weight: {description: "Weight of the landing rows.", type: number, minimum: 0, default: 10.0}
          com_weight: {description: "Weight of the centre-of-mass rows.", type: number, minimum: 0, default: 10.0}
          root_position_weight: {description: "Weight of the root position tracking rows.", type: number, minimum: 0, default: 0.1}
          root_orientation_weight: {description: "Weight of the root orientation tracking rows.", type: number, minimum: 0, default: 30.0}
          joint_weight: {description: "Weight of the joint tracking rows.", type: number, minimum: 0, default: 1.0}
          stance_leg_weight: {description: "Weight of the joint tracking rows of a stance foot's leg (weak: the planted foot and the centre of mass place the pelvis).", type: number, minimum: 0, default: 0.05}
          effort_weight: {description: "Weight of the joint torques relative to their limits.", type: number, minimum: 0, default: 0.3}
          regularisation: {description: "Weight of the friction-pyramid coefficients (weight-normalised).", type: number, minimum: 0, default: 0.001}
      optimiser:
        description: "The trajectory optimiser (src/e2h/control/optimiser.py): receding-horizon sampling MPC (MPPI over mujoco.rollout) of the servo targets in the env's residual action space; the experts the policy is distilled from. Offline, slower than real time."
        type: object
        default: {}
        additionalProperties: false
        properties:
          horizon_s: {description: "Planning horizon, s.", type: number, exclusiveMinimum: 0, default: 0.8}
          n_knots: {description: "Action knots over the horizon (linear interpolation between them).", type: integer, minimum: 2, default: 5}
          samples: {description: "Rolled-out plans per iteration (the nominal included).", type: integer, minimum: 2, default: 16}
          iterations: {description: "Sampling iterations per control step.", type: integer, minimum: 1, default: 1}
          noise: {description: "Standard deviation of the knot perturbations, action units ([-1, 1]).", type: number, minimum: 0, default: 0.3}
          temperature: {description: "MPPI temperature as a share of the samples' mean cost above the best.", type: number, exclusiveMinimum: 0, default: 0.3}
          keypoint_weight: {description: "Cost of the world keypoint error (weighted mean squared distance, m^2).", type: number, minimum: 0, default: 100.0}
          pelvis_weight: {description: "Weight of the pelvis keypoint relative to the others.", type: number, minimum: 0, default: 3.0}
          orientation_weight: {description: "Cost of the root orientation error (1 - |<q, q_ref>|).", type: number, minimum: 0, default: 20.0}
          joint_weight: {description: "Cost of the joint angle error (mean squared, rad^2).", type: number, minimum: 0, default: 1.0}
          action_weight: {description: "Cost of the residual actions (mean squared).", type: number, minimum: 0, default: 0.05}
          action_rate_weight: {description: "Cost of the change of the residual actions from step to step (mean squared, from the last executed action on): smooth experts.", type: number, minimum: 0, default: 1.0}
          fall_penalty: {description: "Cost per step with the root below the fall height.", type: number, minimum: 0, default: 100.0}
          terminal_weight: {description: "Factor on the last step's cost of the horizon.", type: number, minimum: 0, default: 3.0}
          warm_start: {description: "First plan: the inverse-dynamics feed-forward of the reference (servo offsets that give the physics check's torques) or the reference itself.", type: string, enum: [inverse_dynamics, reference], default: inverse_dynamics}
          clips: {description: "Which clips the DAG runs it on: none, the training clips of the control keywords (train), or those and the held-out evaluation clips (all: the eval table gets an optimiser row).", type: string, enum: [none, train, all], default: none}
      distill:
        description: "The distilled policy (src/e2h/control/distill.py, control.policy: distill): behaviour cloning on the optimiser's state-action data, DAgger with the optimiser as teacher, PPO (+ AMP) fine-tuning."
        type: object
        default: {}
        additionalProperties: false
        properties:
          bc_epochs: {description: "Behaviour-cloning epochs on the optimiser's executions.", type: integer, minimum: 0, default: 30}
          bc_lr: {description: "Adam learning rate of behaviour cloning (and of the DAgger refits).", type: number, exclusiveMinimum: 0, default: 1.0e-3}
          bc_batch: {description: "Minibatch size of behaviour cloning.", type: integer, minimum: 1, default: 256}
          dagger_rounds: {description: "DAgger rounds (student episodes labelled by the optimiser, then a refit).", type: integer, minimum: 0, default: 3}
          dagger_episodes: {description: "Student episodes per training clip and round (more where the student fell, fail_weight).", type: integer, minimum: 1, default: 2}
          dagger_epochs: {description: "Refit epochs after each DAgger round (on all data so far).", type: integer, minimum: 0, default: 10}
          dagger_beta: {description: "In round i the teacher's action is executed with probability dagger_beta^(i+1), else the student's.", type: number, minimum: 0, maximum: 1, default: 0.5}
          dagger_max_s: {description: "Longest DAgger episode, s (from a random frame).", type: number, exclusiveMinimum: 0, default: 1.5}
          fail_weight: {description: "A clip's weight in the next round and in fine-tuning is 1 + fail_weight x the student's fall rate on it.", type: number, minimum: 0, default: 2.0}
          max_tilt_deg: {description: "Early termination of the training envs (DAgger, fine-tuning): root tilt from the reference orientation, degrees (evaluation keeps control.env's).", type: number, exclusiveMinimum: 0, default: 40.0}
          max_root_error_m: {description: "Early termination of the training envs: root (anchor) position error from the reference, m.", type: number, exclusiveMinimum: 0, default: 0.3}
          log_std_init: {description: "Log standard deviation of the policy's actions when fine-tuning starts (the distilled student is close already).", type: number, default: -2.0}
          finetune_timesteps: {description: "PPO (+ AMP) fine-tuning environment steps (control.ppo's other settings).", type: integer, minimum: 0, default: 20000}
          finetune_lr: {description: "PPO learning rate of the fine-tuning.", type: number, exclusiveMinimum: 0, default: 1.0e-4}
      eval:
        type: object
        default: {}
        additionalProperties: false
        properties:
          episodes: {description: "Episodes per clip and controller.", type: integer, minimum: 1, default: 2}
          randomize: {description: "Evaluate with the randomisation settings on.", type: boolean, default: true}
          wbc: {description: "Evaluate the whole-body controller (control.wbc) beside the open-loop replay and the policy (controller wbc in eval.tsv).", type: boolean, default: true}
      render:
        type: object
        default: {}
        additionalProperties: false
        properties:
          width: {description: "Render width, px.", type: integer, minimum: 16, default: 320}
          height: {description: "Render height, px.", type: integer, minimum: 16, default: 240}
          fps: {description: "GIF frame rate.", type: integer, minimum: 1, maximum: 50, default: 25}
          max_seconds: {description: "Longest render, s.", type: number, exclusiveMinimum: 0, default: 4.0}

  closedloop:
    description: >
      The closed loop with neural feedback (src/e2h/closedloop): per subject × vocabulary ×
      strategy, episodes of an intended keyword; each attempt draws a held-out EEG trial of it
      (the decoder's out-of-fold probabilities), the strategy picks a keyword, the robot executes
      a generated clip of its motion with the control policy (measured executions, rule
      execute_motions) and the motion judge rates the executed motion; the subject retries until
      success or the time budget runs out.
    type: object
    default: {}
    additionalProperties: false
    properties:
      decoders:
        description: Decoders whose held-out trials drive the loop (each must be in decoder.decoders); chance is the floor to beat.
        type: array
        items: {type: string}
        minItems: 1
        default: [conformer, chance]
      strategies:
        description: Retry strategies; naive = independent attempts (the paper), feedback_aware = rejected keywords down-weighted, evidence accumulated across attempts.
        type: array
        items: {type: string, enum: [naive, feedback_aware]}
        minItems: 1
        default: [naive, feedback_aware]
      controllers:
        description: "What executes the decoded keyword's clip: policy = the control policy in MuJoCo (the robot); kinematic = the generated robot clip judged without physics, a reference for what a perfect tracker would give."
        type: array
        items: {type: string, enum: [policy, kinematic]}
        minItems: 1
        uniqueItems: true
        default: [policy, kinematic]
      budget_s: {description: "Time budget of one intent (the paper's 3 minutes), s.", type: number, exclusiveMinimum: 0, default: 180.0}
      episodes_per_intent: {description: "Episodes per intended keyword, subject, vocabulary, strategy and decoder.", type: integer, minimum: 1, default: 10}
      rollouts_per_clip: {description: "Measured executions (MuJoCo rollouts with the evaluation's randomisation) per generated clip.", type: integer, minimum: 1, default: 2}
      protocol:
        description: >
          The attempt's fixed timing, s. An attempt is fixation + cue + thinking (the EEG
          protocol), decoding and generation (decode_s, generation_s), the execution (its simulated
          duration), the subject's decision, then (when it failed) the robot's return to its start stance (executed and timed in the
          simulator, or fall_reset_s after a fall) and a rest before the next one. decide_s, rest_s,
          fall_reset_s, decode_s and generation_s are assumptions (the paper gives none), stated
          in the README.
        type: object
        default: {}
        additionalProperties: false
        properties:
          fixation_s: {description: "Fixation cross; null → synth.eeg.protocol.fixation_s.", type: [number, "null"], minimum: 0, default: null}
          cue_s: {description: "Cue; null → synth.eeg.protocol.cue_s.", type: [number, "null"], minimum: 0, default: null}
          thinking_s: {description: "Silent-speech window; null → synth.eeg.protocol.speech_s.", type: [number, "null"], exclusiveMinimum: 0, default: null}
          decide_s: {description: "The subject's accept/retry answer after the motion ends (they watched it during the execution).", type: number, minimum: 0, default: 2.0}
          rest_s: {description: "Rest after a failed attempt, before the next fixation.", type: number, minimum: 0, default: 2.0}
          fall_reset_s: {description: "Putting a fallen robot back on its feet at the stance (replaces the return to the stance after a fall).", type: number, minimum: 0, default: 20.0}
          decode_s:
            description: >
              Decoding one trial, s. A number = the same in every run (the default, 0.05, bounds
              the paper-size Conformer's 26-29 ms per trial incl. decimation and the wavelet
              transform, p95 33 ms, one thread of a 2-core CPU: bench/decoder_latency.py);
              measured = the closed-loop decoder's median wall time on this machine, without the
              wavelet transform (then two runs of one config can give different tables: an
              attempt near the budget's end counts or not). The measured time is in the result
              JSON (runs[].measured_latency) and MLflow either way.
            oneOf:
              - {type: number, minimum: 0}
              - {type: string, enum: [measured]}
            default: 0.05
          generation_s:
            description: >
              Generating one clip, s. A number = the same for every keyword and run (the default,
              0.35, bounds the 227-332 ms of LM + decoder + retargeting for a 4 s clip, one
              thread: bench/generation_latency.py, docs/motion.md); measured = per keyword, LM +
              decoder timed on this machine by execute_motions (generation_latency.json), with
              the same caveat as decode_s.
            oneOf:
              - {type: number, minimum: 0}
              - {type: string, enum: [measured]}
            default: 0.35
      fresh:
        description: >
          Fresh trials (synthetic subjects; src/e2h/closedloop/fresh.py, rule fresh_trials): every
          attempt draws a new trial from the subject's own generator (same subject model and
          session), with its artefacts, cleaned by the subject's fitted preprocessing and decoded
          by each closed-loop decoder's final model. Off, or real recordings: attempts replay the
          decoders' held-out trials.
        type: object
        default: {}
        additionalProperties: false
        properties:
          enabled: {description: "Draw fresh trials for synthetic subjects.", type: boolean, default: true}
          trials_per_keyword: {description: "Fresh trials per keyword and adaptation level, drawn without replacement within an episode and reshuffled when used up: at least the attempts an episode can make (180 s / ~12 s per attempt = 15), so every attempt sees a new trial (summary column repeated_trial_share).", type: integer, minimum: 1, default: 15}
          session: {description: "The session whose subject model draws them (with synth.eeg.signal.session_drift > 0, a session after the recorded ones is a new day the decoders never saw).", type: integer, minimum: 1, default: 1}
      adaptation:
        description: >
          The subject adapts after a failure: each failed attempt raises its SNR by a step (dB) up
          to cap_db, the paper's neural feedback. One closed-loop condition per step; 0 = no
          adaptation. Needs fresh trials (synthetic subjects): real recordings run step 0 only.
        type: object
        default: {}
        additionalProperties: false
        properties:
          steps_db: {description: "SNR increase per failed attempt, dB, one condition each.", type: array, items: {type: number, minimum: 0}, minItems: 1, uniqueItems: true, default: [0.0, 1.0]}
          cap_db: {description: "The largest SNR increase, dB.", type: number, minimum: 0, default: 3.0}
      return_stance:
        description: The robot's way back to its start stance after a failed attempt (src/e2h/closedloop/stance.py), executed by the same controller in MuJoCo during the execution measurement.
        type: object
        default: {}
        additionalProperties: false
        properties:
          joint_speed_rad_s: {description: "Speed of the largest joint change on the way back, rad/s (minimum-jerk profile).", type: number, exclusiveMinimum: 0, default: 1.0}
          settle_s: {description: "Standing still at the stance at the end, s.", type: number, minimum: 0, default: 0.5}
          min_s: {description: "Shortest way back, s.", type: number, exclusiveMinimum: 0, default: 0.5}
      feedback_aware:
        type: object
        default: {}
        additionalProperties: false
        properties:
          reject_weight:
            description: >
              P(the subject rejects | the robot acted on the intended keyword): the likelihood
              factor per rejection of a keyword. measured = per keyword, from the controller's
              measured executions (fell or judged as another motion, Beta(1, 1) prior;
              src/e2h/closedloop/calibration.py); a number in (0, 1] = the same for every keyword
              (1 = rejections ignored).
            oneOf:
              - {type: number, exclusiveMinimum: 0, maximum: 1}
              - {type: string, enum: [measured]}
            default: measured
          calibrate: {description: "Scale the decoder's probabilities by one temperature fitted on its out-of-fold predictions (predictions.tsv) before the evidence adds up; false = raw probabilities.", type: boolean, default: true}
          memory: {description: "Attempts whose evidence accumulates, the latest ones (null: all of the episode's); rejections count for the whole episode either way. 3: on a day the decoder never saw its errors repeat, and evidence summed over every attempt outgrows the rejections (docs/closedloop.md).", type: [integer, "null"], minimum: 1, default: 3}
      report:
        type: object
        default: {}
        additionalProperties: false
        properties:
          attempts: {description: "Attempts of one example episode rendered in the subject report.", type: integer, minimum: 1, default: 3}
          frames: {description: "Frames per rendered attempt.", type: integer, minimum: 1, default: 5}

  live:
    description: >
      The live loop (src/e2h/live, `e2h live run`): EEG and cue markers over LSL, the subject's
      fitted preprocessing applied causally, the subject's final decoder, generated motion executed
      by the controller in MuJoCo in real time, feedback on a page served on loopback, the
      closed-loop strategies deciding retries. `e2h live replay` plays a recording as those streams.
    type: object
    default: {}
    additionalProperties: false
    properties:
      stream: {description: "Name of the LSL EEG stream (the replay's is this name).", type: string, minLength: 1, default: e2h-eeg}
      marker_stream: {description: "Name of the LSL marker stream of the cues (string markers: the keyword); null → <stream>-annotations, the replay player's.", type: [string, "null"], default: null}
      buffer_s: {description: "Seconds of EEG the stream buffer keeps (≥ the trial window plus the slowest attempt).", type: number, minimum: 5, default: 60.0}
      stall_s: {description: "No new EEG sample for this long while a trial window is awaited = a stall: the attempt is skipped and reported.", type: number, exclusiveMinimum: 0, default: 1.5}
      max_gap_s: {description: "A hole in the EEG timestamps longer than this inside a trial window = dropped samples: the attempt is skipped and reported.", type: number, exclusiveMinimum: 0, default: 0.05}
      decoder: {description: "The subject's decoder that decodes each trial (its final model, results/eeg/sub-XX/vocab-V/<decoder>/model.pt).", type: string, default: conformer}
      vocab: {description: "Vocabulary of the live task.", type: string, enum: ["6", "24"], default: "6"}
      strategy: {description: "Retry strategy of the closed loop (closedloop.feedback_aware for its settings).", type: string, enum: [naive, feedback_aware], default: feedback_aware}
      controller: {description: "policy = the control policy executes the generated clip in MuJoCo in real time; wbc = the whole-body controller (control.wbc) does, also in real time; kinematic = the generated clip is replayed without physics. The feedback-aware strategy's measured rejection likelihoods come from this controller's executions in the workflow (for wbc: execute_motions run with control.controller: wbc).", type: string, enum: [policy, wbc, kinematic], default: policy}
      respond: {description: "Who accepts or retries each attempt: simulated = the motion judge's verdict on the executed motion (unattended episodes); page = a person presses accept / retry on the page.", type: string, enum: [simulated, page], default: simulated}
      response_timeout_s: {description: "With respond = page: seconds to wait for a key press before the attempt counts as rejected.", type: number, exclusiveMinimum: 0, default: 30.0}
      host: {description: "Address of the feedback page; loopback only.", type: string, enum: [127.0.0.1, localhost], default: 127.0.0.1}
      port: {description: "Port of the feedback page (0: any free port).", type: integer, minimum: 0, maximum: 65535, default: 8765}
      pose_fps: {description: "Robot poses (keypoint positions) sent to the page per second; the page draws the robot from them.", type: integer, minimum: 1, maximum: 100, default: 25}
