//! Pictures of the window for scripts: a PNG screenshot of the whole window, or an animated GIF
//! of the 3D view over the next frames (cropped to it, at half size). egui hands a screenshot
//! over a frame or two after it is asked for, so each waits across frames.

use anyhow::{Result, anyhow};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Where egui's screenshot callback leaves the picture.
type Slot = Arc<Mutex<Option<Arc<egui::ColorImage>>>>;

/// The pictures being taken.
#[derive(Default)]
pub struct Capture {
    slot: Slot,
    shot: Option<PathBuf>,
    recording: Option<(u32, PathBuf, Vec<image::RgbaImage>)>,
}

impl Capture {
    /// Asks for a screenshot to be written to `path`.
    pub fn screenshot(&mut self, ctx: &egui::Context, path: PathBuf) {
        self.request(ctx);
        self.shot = Some(path);
    }

    /// Starts recording `frames` frames of the 3D view into the GIF at `path`.
    pub fn record(&mut self, ctx: &egui::Context, frames: u32, path: PathBuf) {
        self.recording = Some((frames, path, Vec::new()));
        ctx.request_repaint();
    }

    /// Takes what egui has handed over (`view`: the 3D view's rectangle in physical pixels),
    /// writes finished pictures, and asks for the next; returns whether a picture is still
    /// being taken (the script waits). An error is a file that could not be written.
    pub fn poll(&mut self, ctx: &egui::Context, view: egui::Rect) -> Result<bool> {
        if let Some((total, path, frames)) = &mut self.recording {
            if let Some(img) = self.slot.lock().ok().and_then(|mut s| s.take()) {
                frames.push(crop_half(&img, view));
            }
            if frames.len() as u32 >= *total {
                let done = save_gif(path, frames);
                self.recording = None;
                done?;
            } else {
                self.request(ctx);
                return Ok(true);
            }
        }
        if let Some(path) = &self.shot {
            let Some(img) = self.slot.lock().ok().and_then(|mut s| s.take()) else {
                ctx.request_repaint();
                return Ok(true);
            };
            let done = save_png(path, &img);
            self.shot = None;
            done?;
        }
        Ok(false)
    }

    fn request(&self, ctx: &egui::Context) {
        let slot = self.slot.clone();
        ctx.request_screenshot(move |img| {
            if let Ok(mut s) = slot.lock() {
                *s = Some(img);
            }
        });
        ctx.request_repaint();
    }
}

fn save_png(path: &Path, img: &egui::ColorImage) -> Result<()> {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or_else(|| anyhow!("a screenshot of the wrong size"))?;
    let mut bytes = Vec::new();
    buf.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    crate::output::write_output(path, &bytes)
}

/// The part of a window picture inside `rect` (physical pixels), at half size.
fn crop_half(img: &egui::ColorImage, rect: egui::Rect) -> image::RgbaImage {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let full = image::RgbaImage::from_raw(w as u32, h as u32, rgba).unwrap_or_default();
    let (x0, y0) = (rect.left().max(0.0) as u32, rect.top().max(0.0) as u32);
    let (x1, y1) = ((rect.right() as u32).min(w as u32), (rect.bottom() as u32).min(h as u32));
    if x1 <= x0 + 2 || y1 <= y0 + 2 {
        return full;
    }
    let view = image::imageops::crop_imm(&full, x0, y0, x1 - x0, y1 - y0).to_image();
    image::imageops::resize(&view, (x1 - x0) / 2, (y1 - y0) / 2, image::imageops::FilterType::Triangle)
}

fn save_gif(path: &Path, frames: &[image::RgbaImage]) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        for f in frames {
            let delay = image::Delay::from_numer_denom_ms(50, 1);
            enc.encode_frame(image::Frame::from_parts(f.clone(), 0, 0, delay))?;
        }
    }
    crate::output::write_output(path, &bytes)
}
