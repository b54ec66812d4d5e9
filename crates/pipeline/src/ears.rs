//! The ears: the phoneme source, chosen by name, and the cuts of many files in one run.

use std::path::{Path, PathBuf};

use xsheet_acoustic::AcousticRecognizer;
use xsheet_core::{Cuts, Error};
use xsheet_pocketsphinx::external::External;
use xsheet_pocketsphinx::{Audio, Input, InputSource, PhonemeSource, PocketSphinx, Recognizer};
use xsheet_whisper::{Whisper, WhisperOptions, Window};

use crate::registry::RecognizerName;

/// How the ears are set up.
#[derive(Debug, Clone, Default)]
pub struct EarsOptions {
    /// The recogniser for audio without a transcript ([`RecognizerName`], by the registry's
    /// names).
    pub recognizer: RecognizerName,
    /// The Whisper model: a name (`tiny.en`, `base`) or a ggml file; `None` for tiny.en.
    pub model: Option<String>,
    /// Threads for Whisper (0: one).
    pub threads: usize,
    /// How utterances meet Whisper's window.
    pub window: Window,
    /// A transcript that does not fit its audio is an error.
    pub strict: bool,
    /// Do not check transcripts against what Whisper hears (faster).
    pub no_check: bool,
    /// Instead of the embedded recognisers, this program (`"my-aligner {audio} {text}"`).
    pub external: Option<String>,
    /// The format the external program prints (default: detected).
    pub external_format: Option<String>,
}

enum Inner {
    Sphinx(Box<PocketSphinx>),
    /// The acoustic model for audio without a transcript, PocketSphinx's aligner for audio with.
    Acoustic {
        recognizer: Box<AcousticRecognizer>,
        aligner: Box<PocketSphinx>,
    },
    External(External),
    /// A source the caller made.
    Given(Box<dyn PhonemeSource + Send>),
}

/// The phoneme source, loaded once.
pub struct Ears {
    inner: Inner,
    name: String,
    notices: Vec<String>,
}

impl std::fmt::Debug for Ears {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ears")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// One file to find the cuts of.
#[derive(Debug, Clone)]
pub struct Job {
    /// The WAV file.
    pub audio: PathBuf,
    /// Its transcript (emotion tags allowed), or `None` to recognise it.
    pub transcript: Option<String>,
}

/// One file's cuts and what was said about it.
#[derive(Debug)]
pub struct FileCuts {
    /// The cuts, or why there are none.
    pub cuts: Result<Cuts, Error>,
    /// Warnings about this file (a truncated WAV, a transcript that does not fit an
    /// utterance), each naming the file.
    pub warnings: Vec<String>,
}

impl Ears {
    /// Loads the source. Falling back (Whisper's model missing under `auto`) is said in
    /// [`Ears::notices`].
    pub fn new(options: &EarsOptions) -> Result<Ears, Error> {
        let mut notices = Vec::new();
        if let Some(command) = &options.external {
            let ext = External::from_command_line(command, options.external_format.clone())?;
            return Ok(Ears {
                inner: Inner::External(ext),
                name: "external".to_string(),
                notices,
            });
        }
        let whisper_options = WhisperOptions {
            model: options
                .model
                .clone()
                .unwrap_or_else(|| xsheet_whisper::ModelName::TinyEn.as_str().to_string()),
            threads: options.threads.max(1),
            window: options.window,
        };
        let (recognizer, whisper) = match &options.recognizer {
            RecognizerName::Acoustic(spec) => {
                let recognizer = Box::new(AcousticRecognizer::new(spec.source()?));
                let mut aligner = PocketSphinx::new(Recognizer::Words)?;
                aligner.strict = options.strict;
                return Ok(Ears {
                    name: PhonemeSource::name(recognizer.as_ref()).to_string(),
                    inner: Inner::Acoustic {
                        recognizer,
                        aligner: Box::new(aligner),
                    },
                    notices,
                });
            }
            RecognizerName::Allphone => (Recognizer::Phones, None),
            RecognizerName::Words => (Recognizer::Words, None),
            RecognizerName::Whisper => (Recognizer::Words, Some(Whisper::new(whisper_options)?)),
            RecognizerName::Auto => match Whisper::new(whisper_options) {
                Ok(w) => (Recognizer::Words, Some(w)),
                Err(xsheet_whisper::Error::Missing(why)) if options.model.is_none() => {
                    notices.push(format!(
                        "recognising with PocketSphinx's words, not Whisper: {why}"
                    ));
                    (Recognizer::Words, None)
                }
                Err(e) => return Err(e.into()),
            },
        };
        let mut sphinx = PocketSphinx::new(recognizer)?;
        sphinx.strict = options.strict;
        sphinx.check = !options.no_check;
        if let Some(w) = whisper {
            sphinx.set_transcriber(Box::new(w));
        }
        let name = sphinx.name().to_string();
        Ok(Ears {
            inner: Inner::Sphinx(Box::new(sphinx)),
            name,
            notices,
        })
    }

    /// Ears made of any phoneme source (a TTS engine's aligner, a recogniser of the caller's):
    /// each file is read (WAV or any format the capture crate reads) and handed over whole.
    pub fn with_source(source: Box<dyn PhonemeSource + Send>) -> Ears {
        Ears {
            name: source.name().to_string(),
            inner: Inner::Given(source),
            notices: Vec::new(),
        }
    }

    /// The source's name (`whisper-tiny.en`, `pocketsphinx`, `pocketsphinx-allphone`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the source said on loading: a fallback it took.
    pub fn notices(&self) -> &[String] {
        &self.notices
    }

    /// Reports progress after each utterance: seconds done and in all, of the current file.
    pub fn set_progress(&mut self, progress: impl FnMut(f64, f64) + Send + 'static) {
        match &mut self.inner {
            Inner::Sphinx(s) | Inner::Acoustic { aligner: s, .. } => s.set_progress(progress),
            Inner::External(_) | Inner::Given(_) => {}
        }
    }

    /// Seconds spent so far hearing words and aligning them (PocketSphinx sources).
    pub fn timing(&self) -> Option<(f64, f64)> {
        match &self.inner {
            Inner::Sphinx(s) => Some(s.timing()),
            Inner::External(_) | Inner::Given(_) | Inner::Acoustic { .. } => None,
        }
    }

    /// The cuts of one WAV file.
    pub fn cuts_of_file(&mut self, audio: &Path, transcript: Option<&str>) -> FileCuts {
        let job = Job {
            audio: audio.to_path_buf(),
            transcript: transcript.map(str::to_string),
        };
        let mut out = None;
        self.cuts_of_files(std::slice::from_ref(&job), |_, r| out = Some(r));
        out.unwrap_or_else(|| FileCuts {
            cuts: Err(Error::engine_message(format!(
                "{}: no result",
                audio.display()
            ))),
            warnings: Vec::new(),
        })
    }

    /// The cuts of 16 kHz samples in memory.
    pub fn cuts_of_samples(
        &mut self,
        samples: &[f32],
        transcript: Option<&str>,
    ) -> Result<Cuts, Error> {
        match &mut self.inner {
            Inner::Sphinx(s) => s.cuts(
                Audio {
                    samples,
                    path: None,
                },
                transcript,
            ),
            Inner::Given(s) => s.cuts(
                Audio {
                    samples,
                    path: None,
                },
                transcript,
            ),
            Inner::Acoustic {
                recognizer,
                aligner,
            } => {
                let audio = Audio {
                    samples,
                    path: None,
                };
                match transcript {
                    Some(_) => aligner.cuts(audio, transcript),
                    None => recognizer.cuts(audio, None),
                }
            }
            Inner::External(_) => Err(Error::Config(
                "an external program reads files, not samples".to_string(),
            )),
        }
    }

    /// The cuts of many files in one run, each handed to `done` with its index as soon as it is
    /// finished (not necessarily in order). The models load once; short clips share Whisper's
    /// window. One file's failure does not stop the others. A recording with sound but no
    /// speech found in it is an error (an empty recording has empty cuts).
    pub fn cuts_of_files(&mut self, jobs: &[Job], mut done: impl FnMut(usize, FileCuts)) {
        self.cuts_of_files_as_found(jobs, |i, mut found| {
            if matches!(&found.cuts, Ok(c) if c.phones.is_empty()) && has_audio(&jobs[i].audio) {
                found.cuts = Err(Error::Recognizer(format!(
                    "{}: no speech was found",
                    jobs[i].audio.display()
                )));
            }
            done(i, found);
        });
    }

    fn cuts_of_files_as_found(&mut self, jobs: &[Job], mut done: impl FnMut(usize, FileCuts)) {
        match &mut self.inner {
            Inner::External(ext) => {
                for (i, job) in jobs.iter().enumerate() {
                    let audio = Audio {
                        samples: &[],
                        path: Some(&job.audio),
                    };
                    let cuts = ext.cuts(audio, job.transcript.as_deref());
                    // The program reads the file itself: no warnings of ours.
                    done(
                        i,
                        FileCuts {
                            cuts,
                            warnings: Vec::new(),
                        },
                    );
                }
            }
            Inner::Acoustic {
                recognizer,
                aligner,
            } => {
                // Audio with a transcript is aligned, the rest heard by the acoustic model.
                let (with, without): (Vec<usize>, Vec<usize>) =
                    (0..jobs.len()).partition(|&i| jobs[i].transcript.is_some());
                if !with.is_empty() {
                    let inputs: Vec<Input<'_>> = with
                        .iter()
                        .map(|&i| Input {
                            source: InputSource::File(&jobs[i].audio),
                            transcript: jobs[i].transcript.as_deref(),
                        })
                        .collect();
                    aligner.cuts_of_many(&inputs, &mut |k, cuts, said| {
                        let i = with[k];
                        let file = jobs[i].audio.display().to_string();
                        let warnings = said
                            .into_iter()
                            .map(|w| {
                                if w.starts_with(&file) {
                                    w
                                } else {
                                    format!("{file}: {w}")
                                }
                            })
                            .collect();
                        let cuts = cuts.map_err(|e| name_file(e, &jobs[i].audio));
                        done(i, FileCuts { cuts, warnings });
                    });
                }
                for i in without {
                    let job = &jobs[i];
                    let mut warnings = Vec::new();
                    let cuts = xsheet_decode::read_all_16k(&job.audio).and_then(|clip| {
                        warnings.extend(clip.warnings().iter().map(ToString::to_string));
                        recognizer
                            .phones(&clip.samples)
                            .map(|phones| Cuts {
                                phones,
                                ..Cuts::default()
                            })
                            .map_err(|e| name_file(e, &job.audio))
                    });
                    done(i, FileCuts { cuts, warnings });
                }
            }
            Inner::Given(source) => {
                for (i, job) in jobs.iter().enumerate() {
                    let mut warnings = Vec::new();
                    let cuts = xsheet_decode::read_all_16k(&job.audio).and_then(|clip| {
                        warnings.extend(clip.warnings().iter().map(ToString::to_string));
                        let samples = clip.quantized();
                        source
                            .cuts(
                                Audio {
                                    samples: &samples,
                                    path: Some(&job.audio),
                                },
                                job.transcript.as_deref(),
                            )
                            .map_err(|e| name_file(e, &job.audio))
                    });
                    done(i, FileCuts { cuts, warnings });
                }
            }
            Inner::Sphinx(sphinx) => {
                let inputs: Vec<Input<'_>> = jobs
                    .iter()
                    .map(|j| Input {
                        source: InputSource::File(&j.audio),
                        transcript: j.transcript.as_deref(),
                    })
                    .collect();
                sphinx.cuts_of_many(&inputs, &mut |i, cuts, said| {
                    // The reader's warnings name the file already; the recogniser's do not.
                    let file = jobs[i].audio.display().to_string();
                    let warnings = said
                        .into_iter()
                        .map(|w| {
                            if w.starts_with(&file) {
                                w
                            } else {
                                format!("{file}: {w}")
                            }
                        })
                        .collect();
                    let cuts = cuts.map_err(|e| name_file(e, &jobs[i].audio));
                    done(i, FileCuts { cuts, warnings });
                });
            }
        }
    }
}

/// Whether the recording has any samples (an empty one has no speech to miss).
fn has_audio(path: &Path) -> bool {
    xsheet_decode::WavSource::open(path).is_ok_and(|s| s.info().output_len() > 0)
}

/// The error, naming the file it concerns.
fn name_file(e: Error, path: &Path) -> Error {
    match e {
        Error::Recognizer(m) if !m.starts_with(&path.display().to_string()) => {
            Error::Recognizer(format!("{}: {m}", path.display()))
        }
        other => other.in_file(path),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acoustic_recognisers_are_chosen_by_name() {
        let c: RecognizerName = "acoustic:gru-r3,lag=4".parse().expect("acoustic");
        match c {
            RecognizerName::Acoustic(spec) => {
                assert_eq!(spec.model, "gru-r3");
                assert_eq!(spec.decoder.lag, 4);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            "acoustic".parse::<RecognizerName>(),
            Ok(RecognizerName::Acoustic(_))
        ));
        let e = "acoustic,bogus=1"
            .parse::<RecognizerName>()
            .expect_err("bad setting");
        assert!(e.to_string().contains("bogus"), "{e}");
        // A model that is not installed is said when the ears load, naming where it looked.
        let e = Ears::new(&EarsOptions {
            recognizer: "acoustic:not-installed".parse().expect("name"),
            ..EarsOptions::default()
        })
        .expect_err("missing model");
        assert!(e.to_string().contains("not-installed"), "{e}");
    }
}
