//! `dlm render RUN_DIR --movie FILE`: a movie of a run's frames, encoded by ffmpeg.
//!
//! `dlm render` draws the frames (the same pictures as its PNGs, one colour range for all, each
//! stamped with its time) into a temporary folder beside FILE, `.<name>.frames.tmp<pid>`, as
//! `frame_000000.png`, `frame_000001.png`, …; ffmpeg (Debian's `ffmpeg`, run as a subprocess)
//! encodes them at `--fps` into a temporary file `.<name>.tmp<pid>` in FILE's folder, which is
//! synced and renamed onto FILE: a reader sees the old movie or the complete new one. The frames
//! folder is removed whether or not the encoding succeeded, and so is the temporary movie on an
//! error. Either temporary name is one that `dlm_core::io::is_temporary` recognises.
//!
//! Formats, by FILE's extension: `.mp4` is H.264 (libx264, `-crf 18`, visually lossless for
//! these flat-coloured pictures, `-movflags +faststart` so that a browser starts playing before
//! the whole file is loaded) and `.webm` is VP9 (libvpx-vp9, constant quality `-crf 30`). Both
//! are 4:2:0 (`yuv420p`), what every player decodes, which needs even sides: a picture with an
//! odd side is padded by one white pixel column or row at the right or bottom.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The program called; found on PATH.
pub const FFMPEG: &str = "ffmpeg";

/// A movie container and codec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MovieFormat {
    /// MP4 with H.264.
    Mp4,
    /// WebM with VP9.
    Webm,
}

impl MovieFormat {
    /// The format named by the extension of `path` (`.mp4` or `.webm`, any case).
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("mp4") => Ok(Self::Mp4),
            Some("webm") => Ok(Self::Webm),
            _ => bail!("--movie {}: the extension says the format: .mp4 (H.264) or .webm (VP9)", path.display()),
        }
    }
    /// ffmpeg's arguments for the container and codec.
    fn args(self) -> &'static [&'static str] {
        match self {
            Self::Mp4 => &["-c:v", "libx264", "-preset", "medium", "-crf", "18", "-movflags", "+faststart", "-f", "mp4"],
            Self::Webm => &["-c:v", "libvpx-vp9", "-crf", "30", "-b:v", "0", "-f", "webm"],
        }
    }
}

/// The name of movie frame `k` in the frames folder (ffmpeg's `frame_%06d.png`).
pub fn frame_name(k: usize) -> String {
    format!("frame_{k:06}.png")
}

/// An error naming ffmpeg unless `ffmpeg -version` runs.
pub fn check_ffmpeg() -> Result<()> {
    match Command::new(FFMPEG).arg("-version").stdout(Stdio::null()).stderr(Stdio::null()).status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => bail!("--movie needs ffmpeg: `{FFMPEG} -version` failed ({s})"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!("--movie needs ffmpeg, which is not installed (not found on PATH); on Debian: apt-get install ffmpeg")
        }
        Err(e) => bail!("--movie needs ffmpeg, which could not be started: {e}"),
    }
}

/// A folder removed (with its files) when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A new, empty folder `.<name>.frames.tmp<pid>` beside `file` (whose folder must exist).
    pub fn beside(file: &Path) -> Result<Self> {
        let dir = folder_of(file);
        if !dir.is_dir() {
            bail!("--movie {}: no such folder {}", file.display(), dir.display());
        }
        let name = file.file_name().with_context(|| format!("--movie {}: not a file name", file.display()))?;
        let path = dir.join(format!(".{}.frames.tmp{}", name.to_string_lossy(), std::process::id()));
        if path.exists() {
            std::fs::remove_dir_all(&path).with_context(|| format!("cannot remove the old frames folder {}", path.display()))?;
        }
        std::fs::create_dir(&path).with_context(|| format!("cannot create the frames folder {}", path.display()))?;
        Ok(Self(path))
    }
    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn folder_of(file: &Path) -> PathBuf {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Encode the `n` frames `frames/frame_%06d.png` at `fps` into `out` (see the module doc);
/// returns the movie's width and height, those of the first frame rounded up to even.
pub fn encode(frames: &Path, n: usize, fps: u16, format: MovieFormat, out: &Path) -> Result<[usize; 2]> {
    let first = frames.join(frame_name(0));
    let (w, h, _) = adapters::render::read_rgb_png(&first)?;
    let name = out.file_name().with_context(|| format!("--movie {}: not a file name", out.display()))?;
    let tmp = folder_of(out).join(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
    let result = (|| -> Result<()> {
        let fps = fps.to_string();
        let output = Command::new(FFMPEG)
            .args(["-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-framerate", &fps, "-start_number", "0", "-i"])
            .arg(frames.join("frame_%06d.png"))
            .args(["-frames:v", &n.to_string(), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:0:0:white", "-pix_fmt", "yuv420p", "-r", &fps])
            .args(format.args())
            .arg(&tmp)
            .stdin(Stdio::null())
            .output()
            .with_context(|| format!("cannot run {FFMPEG}"))?;
        if !output.status.success() {
            let err = String::from_utf8_lossy(&output.stderr);
            let tail: Vec<&str> = err.lines().rev().take(8).collect::<Vec<_>>().into_iter().rev().collect();
            bail!("{FFMPEG} failed ({}) making {}:\n{}", output.status, out.display(), tail.join("\n"));
        }
        std::fs::File::open(&tmp)
            .and_then(|f| f.sync_all())
            .with_context(|| format!("{FFMPEG} wrote no readable {}", tmp.display()))?;
        std::fs::rename(&tmp, out).with_context(|| format!("cannot rename {} to {}", tmp.display(), out.display()))?;
        if let Ok(d) = std::fs::File::open(folder_of(out)) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result?;
    Ok([w + w % 2, h + h % 2])
}
