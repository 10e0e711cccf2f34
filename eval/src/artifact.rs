//! A finished behaviour module as a file: a content-addressed JSON document
//! with everything needed to run it again (chromosome, brain settings,
//! inputs) and where it came from (run, seed, generation, fitness per stage,
//! evaluator version).

use std::path::{Path, PathBuf};

use cambrain_brain::{BrainConfig, Chromosome};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::{Fitness, ModuleInputs, EVALUATOR_VERSION};

/// The `format` field of every artifact this version writes.
pub const ARTIFACT_FORMAT: &str = "cambrain-artifact/1";

/// How a module did in one stage of its schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageResult {
    /// The stage's name.
    pub stage: String,
    /// Best fitness in the stage's last generation.
    pub best: f64,
    /// Generations run in the stage.
    pub generations: u32,
    /// The best re-evaluated (validation) fitness of the stage's last
    /// validation round, if it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<f64>,
}

/// How the champion was chosen: candidates of the final population
/// re-evaluated on validation arenas and trials the training never used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Trials each candidate ran.
    pub trials: u32,
    /// The validation arenas' names.
    pub worlds: Vec<String>,
    /// Each candidate's training fitness and validation fitness, champion
    /// first.
    pub candidates: Vec<(f64, f64)>,
}

/// A finished module.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Artifact {
    /// Always [`ARTIFACT_FORMAT`].
    pub format: String,
    /// The module's name, e.g. `avoid_obstacle`.
    pub module: String,
    /// The run that evolved it.
    pub run: String,
    /// The run's seed.
    pub seed: u64,
    /// The generation (within the last stage) the champion comes from.
    pub generation: u32,
    /// The evaluator version that scored it.
    pub evaluator: String,
    /// CA and I/O settings.
    pub brain: BrainConfig,
    /// Which sensors feed it.
    pub inputs: ModuleInputs,
    /// The fitness function it was evolved for.
    pub fitness: Fitness,
    /// How it did, stage by stage.
    pub stages: Vec<StageResult>,
    /// The chromosome: one byte per cell, as lower-case hex.
    pub chromosome: String,
    /// How the champion was chosen on validation, if it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<Validation>,
}

/// An artifact file that cannot be used.
#[derive(Debug, Error)]
pub enum ArtifactError {
    /// Reading or writing failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not an artifact, or a broken one.
    #[error("{file}: {why}")]
    Invalid {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
}

impl Artifact {
    /// An artifact of `chromo` with the current evaluator version.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        module: &str,
        run: &str,
        seed: u64,
        generation: u32,
        brain: BrainConfig,
        inputs: ModuleInputs,
        fitness: Fitness,
        stages: Vec<StageResult>,
        chromo: &Chromosome,
    ) -> Self {
        Self {
            format: ARTIFACT_FORMAT.into(),
            module: module.into(),
            run: run.into(),
            seed,
            generation,
            evaluator: EVALUATOR_VERSION.into(),
            brain,
            inputs,
            fitness,
            stages,
            chromosome: chromo.segments().iter().map(|b| format!("{b:02x}")).collect(),
            validation: None,
        }
    }

    /// The JSON text (pretty, stable field order).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("artifacts always serialise") + "\n"
    }

    /// SHA-256 of [`Artifact::to_json`], hex.
    pub fn hash(&self) -> String {
        Sha256::digest(self.to_json().as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// The champion as a driver: its brain grown from the chromosome, pruned
    /// to the cells that can reach an output (the same wheel speeds).
    pub fn driver(&self) -> Result<crate::BrainDriver, ArtifactError> {
        let invalid = |why: String| ArtifactError::Invalid {
            file: format!("the {} artifact of run {}", self.module, self.run),
            why,
        };
        let c = self.chromosome().map_err(invalid)?;
        crate::BrainDriver::new(&self.brain, &c, self.inputs, true).map_err(|e| invalid(e.to_string()))
    }

    /// The chromosome, checked against the brain's space.
    pub fn chromosome(&self) -> Result<Chromosome, String> {
        let s = &self.chromosome;
        if s.len() % 2 != 0 {
            return Err(format!("chromosome has an odd number of hex digits ({})", s.len()));
        }
        let bytes: Result<Vec<u8>, _> = (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16))
            .collect();
        let bytes = bytes.map_err(|_| "chromosome is not hex".to_string())?;
        let dims = self.brain.space().map_err(|e| e.to_string())?;
        Chromosome::from_segments(dims, bytes).map_err(|e| e.to_string())
    }

    /// Writes it as `<dir>/<module>-<first 16 hex digits of its hash>.json`
    /// (atomically: a temporary file, then a rename); returns the path.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, ArtifactError> {
        let path = dir.join(format!("{}-{}.json", self.module, &self.hash()[..16]));
        let io = |source| ArtifactError::Io {
            file: path.display().to_string(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        // Temporary file, fsync, rename, fsync of the folder: the file is
        // whole or absent, even after a power cut.
        let tmp = path.with_extension("json.tmp");
        let written = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            std::io::Write::write_all(&mut f, self.to_json().as_bytes())?;
            f.sync_all()
        })();
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(e));
        }
        std::fs::rename(&tmp, &path).map_err(io)?;
        std::fs::File::open(dir).and_then(|d| d.sync_all()).map_err(io)?;
        Ok(path)
    }

    /// Reads and checks an artifact file.
    pub fn load(path: &Path) -> Result<Self, ArtifactError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ArtifactError::Io {
            file: file.clone(),
            source,
        })?;
        let a: Artifact = serde_json::from_str(&text).map_err(|e| ArtifactError::Invalid {
            file: file.clone(),
            why: e.to_string(),
        })?;
        if a.format != ARTIFACT_FORMAT {
            return Err(ArtifactError::Invalid {
                file,
                why: format!("format {:?}, expected {ARTIFACT_FORMAT:?}", a.format),
            });
        }
        a.brain.validate().map_err(|e| ArtifactError::Invalid {
            file: file.clone(),
            why: e.to_string(),
        })?;
        a.chromosome().map_err(|why| ArtifactError::Invalid { file, why })?;
        Ok(a)
    }
}

/// Every artifact under `out/*/artifacts/` (the runs' output folders, as
/// `cambrain run` and `coordinator` write them), sorted by path. A `.json`
/// file there that does not load is told to `skipped` and left out; other
/// files (a save's `.json.tmp`) are not looked at.
pub fn find(out: &Path, mut skipped: impl FnMut(&ArtifactError)) -> Vec<(PathBuf, Artifact)> {
    let mut found = Vec::new();
    for run in std::fs::read_dir(out).into_iter().flatten().flatten() {
        let files = std::fs::read_dir(run.path().join("artifacts"))
            .into_iter()
            .flatten()
            .flatten();
        for path in files
            .map(|f| f.path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
        {
            match Artifact::load(&path) {
                Ok(a) => found.push((path, a)),
                Err(e) => skipped(&e),
            }
        }
    }
    found.sort_by(|a, b| a.0.cmp(&b.0));
    found
}

/// The artifact of `module` (of `run`, if given) under `out` whose file
/// was written last (see [`find`]).
pub fn newest(
    out: &Path,
    module: &str,
    run: Option<&str>,
    skipped: impl FnMut(&ArtifactError),
) -> Option<(PathBuf, Artifact)> {
    find(out, skipped)
        .into_iter()
        .filter(|(_, a)| a.module == module && run.map_or(true, |r| a.run == r))
        .max_by_key(|(p, _)| std::fs::metadata(p).and_then(|m| m.modified()).ok())
}

/// The artifact of `module` in `dir` (a run's `artifacts/` folder), if
/// there is one; several of one module are an error that names the files,
/// since the survival experiment and the study need exactly one.
pub fn find_module(dir: &Path, module: &str) -> Result<Option<Artifact>, ArtifactError> {
    let folder = dir.display().to_string();
    let entries = std::fs::read_dir(dir).map_err(|source| ArtifactError::Io {
        file: folder.clone(),
        source,
    })?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    let mut found: Vec<(PathBuf, Artifact)> = Vec::new();
    for p in paths.into_iter().filter(|p| p.extension().is_some_and(|e| e == "json")) {
        let a = Artifact::load(&p)?;
        if a.module == module {
            found.push((p, a));
        }
    }
    match found.len() {
        0 | 1 => Ok(found.pop().map(|(_, a)| a)),
        n => Err(ArtifactError::Invalid {
            file: folder,
            why: format!(
                "{n} {module} artifacts ({}); keep one in the folder",
                found
                    .iter()
                    .map(|(p, _)| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// The one `avoid_obstacle` and the one `follow_light` artifact in `dir`
/// (see [`find_module`]); a folder without one of them is an error.
pub fn find_modules(dir: &Path) -> Result<(Artifact, Artifact), ArtifactError> {
    let one = |module: &str| {
        find_module(dir, module)?.ok_or_else(|| ArtifactError::Invalid {
            file: dir.display().to_string(),
            why: format!("no {module} artifact (a run's artifacts/ folder has one)"),
        })
    };
    Ok((one("avoid_obstacle")?, one("follow_light")?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn sample() -> Artifact {
        let cfg = BrainConfig::default();
        let c = Chromosome::random(cfg.space().unwrap(), 0.08, &mut rand_pcg::Pcg64Mcg::seed_from_u64(1));
        let stages = vec![StageResult {
            stage: "straight".into(),
            best: 0.5,
            generations: 3,
            validation: None,
        }];
        Artifact::new(
            "avoid_obstacle",
            "r1",
            7,
            2,
            cfg,
            ModuleInputs::Ir,
            Fitness::AvoidObstacle,
            stages,
            &c,
        )
    }

    #[test]
    fn find_lists_the_runs_artifacts_and_newest_picks_the_last_written() {
        let out = std::env::temp_dir().join(format!("cambrain-artifact-find-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let a = sample();
        let mut b = sample();
        b.run = "r2".into();
        b.seed = 8;
        let mut c = sample();
        c.module = "follow_light".into();
        let pa = a.save(&out.join("r1").join("artifacts")).unwrap();
        let pb = b.save(&out.join("r2").join("artifacts")).unwrap();
        let pc = c.save(&out.join("r1").join("artifacts")).unwrap();
        // Not artifacts: a broken one (told, left out), a save's temporary
        // file and a folder without artifacts (not looked at).
        std::fs::write(out.join("r1/artifacts/broken.json"), "{").unwrap();
        std::fs::write(out.join("r1/artifacts/x.json.tmp"), "{").unwrap();
        std::fs::create_dir_all(out.join("empty")).unwrap();
        let mut told = Vec::new();
        let found = find(&out, |e| told.push(e.to_string()));
        let paths: Vec<&PathBuf> = found.iter().map(|(p, _)| p).collect();
        let mut want = vec![&pa, &pb, &pc];
        want.sort();
        assert_eq!(paths, want);
        assert_eq!(told.len(), 1, "{told:?}");
        assert!(told[0].contains("broken.json"), "{told:?}");
        // r2's copy of avoid_obstacle is written last: newest of the two,
        // unless the run is named.
        let old = std::time::SystemTime::now() - std::time::Duration::from_secs(60);
        std::fs::File::options()
            .write(true)
            .open(&pa)
            .unwrap()
            .set_modified(old)
            .unwrap();
        let pick = |run| newest(&out, "avoid_obstacle", run, |_| ()).map(|(p, _)| p);
        assert_eq!(pick(None), Some(pb.clone()));
        assert_eq!(pick(Some("r1")), Some(pa.clone()));
        assert_eq!(pick(Some("r3")), None);
        assert_eq!(newest(&out, "recharge", None, |_| ()), None);
        assert!(find(&out.join("absent"), |_| ()).is_empty());
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn find_modules_wants_one_of_each_and_names_the_extra_files() {
        let out = std::env::temp_dir().join(format!("cambrain-artifact-pair-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let avoid = sample();
        let mut follow = sample();
        follow.module = "follow_light".into();
        let dir = out.join("artifacts");
        avoid.save(&dir).unwrap();
        let lone = find_modules(&dir).unwrap_err().to_string();
        assert!(lone.contains("no follow_light artifact"), "{lone}");
        follow.save(&dir).unwrap();
        let (a, f) = find_modules(&dir).unwrap();
        assert_eq!(
            (a.module.as_str(), f.module.as_str()),
            ("avoid_obstacle", "follow_light")
        );
        assert_eq!(f.chromosome, follow.chromosome);
        let mut other = sample();
        other.seed = 99;
        let extra = other.save(&dir).unwrap();
        let two = find_modules(&dir).unwrap_err().to_string();
        assert!(two.contains("2 avoid_obstacle artifacts"), "{two}");
        assert!(two.contains(&extra.display().to_string()), "{two}");
        assert!(find_modules(&out.join("absent")).is_err());
        assert!(find_module(&dir, "follow_light").unwrap().is_some());
        assert!(find_module(&dir, "recharge").unwrap().is_none());
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn save_load_round_trip_under_its_hash() {
        let dir = std::env::temp_dir().join(format!("cambrain-artifact-{}", std::process::id()));
        let a = sample();
        let p = a.save(&dir).unwrap();
        assert!(p.file_name().unwrap().to_str().unwrap().starts_with("avoid_obstacle-"));
        let b = Artifact::load(&p).unwrap();
        assert_eq!(a, b);
        assert_eq!(b.chromosome().unwrap().segments().len(), 576);
        // Corrupt: a broken chromosome, a wrong format, not JSON.
        for (bad, needle) in [
            (a.to_json().replace(&a.chromosome[..4], "zz00"), "not hex"),
            (a.to_json().replace(ARTIFACT_FORMAT, "other/9"), "format"),
            ("{".to_string(), "EOF"),
        ] {
            std::fs::write(dir.join("bad.json"), bad).unwrap();
            let e = Artifact::load(&dir.join("bad.json")).unwrap_err().to_string();
            assert!(e.contains("bad.json") && e.contains(needle), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
