//! Buffers (the BIN chunk, `data:` URIs or files read through the caller), buffer views
//! and accessors (strides, sparse blocks, normalized integers), checked against the data
//! before anything is allocated.

use super::loader::{non_empty, parse_error, Loader};
use super::uri::{decode_data_uri, relative_path};
use super::{MAX_BUFFER_BYTES, MAX_UNBACKED_ELEMENTS};
use crate::messages::show;
use ::gltf::json;
use json::accessor::{ComponentType, Type as AccessorType};
use json::validation::Checked;
use radiosity::Result;
use std::borrow::Cow;

/// Where a buffer's or image's bytes come from.
pub(super) enum UriSource {
    /// Decoded from a `data:` URI.
    Data(Vec<u8>),
    /// A relative path, for `read`.
    File(String),
}

/// How to read the elements of an accessor or sparse block from a buffer view.
#[derive(Clone, Copy)]
pub(super) struct Layout {
    /// Byte offset of the first element within the view.
    pub(super) offset: u64,
    /// Number of elements.
    pub(super) count: u64,
    pub(super) component: ComponentType,
    /// Components per element.
    pub(super) multiplicity: usize,
    pub(super) normalized: bool,
    /// Use the view's `byteStride` (accessor data); otherwise elements are tightly packed.
    pub(super) strided: bool,
}

impl<'a> Loader<'a, '_> {
    /// Where a URI's bytes come from: decoded `data:` or a checked relative path.
    pub(super) fn resolve_uri(&self, uri: &str, what: &str) -> Result<UriSource> {
        if uri
            .get(..5)
            .is_some_and(|s| s.eq_ignore_ascii_case("data:"))
        {
            return decode_data_uri(uri)
                .map(UriSource::Data)
                .map_err(|e| self.error(format!("{what}: invalid data: URI: {e}")));
        }
        relative_path(uri, self.options)
            .map(UriSource::File)
            .map_err(|e| self.error(format!("{what}: uri {}: {e}", show(uri))))
    }

    /// A buffer's bytes, loaded on first use, truncated to its `byteLength`.
    pub(super) fn buffer(&mut self, index: usize) -> Result<&[u8]> {
        let root = self.root;
        let Some(buffer) = root.buffers.get(index) else {
            return Err(self.error(format!(
                "buffer {index} does not exist (the file has {} buffers)",
                root.buffers.len()
            )));
        };
        let declared = buffer.byte_length.0;
        let label = match non_empty(&buffer.name) {
            Some(name) => format!("buffer {index} {}", show(name)),
            None => format!("buffer {index}"),
        };
        if declared > MAX_BUFFER_BYTES {
            return Err(self.error(format!(
                "{label} declares {declared} bytes; buffers of more than {MAX_BUFFER_BYTES} \
                 bytes are not supported"
            )));
        }
        let loaded = self.buffers.get(index).is_some_and(Option::is_some);
        if !loaded {
            let data: Cow<'a, [u8]> = match &buffer.uri {
                None => match self.bin {
                    Some(bin) if index == 0 => Cow::Borrowed(bin),
                    _ => {
                        return Err(self.error(format!(
                            "{label} has no uri{}",
                            if self.bin.is_some() {
                                " (only buffer 0 may refer to the BIN chunk)"
                            } else {
                                " and the file has no BIN chunk"
                            }
                        )))
                    }
                },
                Some(uri) => match self.resolve_uri(uri, &label)? {
                    UriSource::Data(data) => Cow::Owned(data),
                    UriSource::File(path) => match (self.read)(&path) {
                        Ok(data) => Cow::Owned(data),
                        Err(reason) => {
                            return Err(self.error(format!(
                                "cannot read {label} from {}: {reason}",
                                show(&path)
                            )))
                        }
                    },
                },
            };
            if (data.len() as u64) < declared {
                return Err(self.error(format!(
                    "{label} declares {declared} bytes but its data has only {}",
                    data.len()
                )));
            }
            if let Some(slot) = self.buffers.get_mut(index) {
                *slot = Some(data);
            }
        }
        let data = self.buffers.get(index).and_then(Option::as_deref);
        Ok(data
            .and_then(|d| d.get(..declared as usize))
            .unwrap_or_default())
    }

    /// A buffer view's bytes and its `byteStride`, checked against its buffer.
    pub(super) fn view(&mut self, index: usize, what: &str) -> Result<(&[u8], Option<usize>)> {
        let root = self.root;
        let file = self.file;
        let Some(view) = root.buffer_views.get(index) else {
            return Err(self.error(format!(
                "{what} refers to buffer view {index}, which does not exist (the file has {} \
                 buffer views)",
                root.buffer_views.len()
            )));
        };
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let length = view.byte_length.0;
        let buffer_index = view.buffer.value();
        let data = self.buffer(buffer_index)?;
        let range = offset
            .checked_add(length)
            .filter(|&end| end <= data.len() as u64)
            .and_then(|end| data.get(offset as usize..end as usize));
        match range {
            Some(bytes) => Ok((bytes, view.byte_stride.map(|s| s.0))),
            None => Err(parse_error(
                file,
                format!(
                    "buffer view {index} (offset {offset}, length {length}) lies outside \
                     buffer {buffer_index} ({} bytes)",
                    data.len()
                ),
            )),
        }
    }

    /// The components of an accessor, flattened (`count × multiplicity` values), converted
    /// to f64 (normalized integers mapped to [0, 1] or [−1, 1] when `allow_normalized`).
    pub(super) fn read_accessor(
        &mut self,
        index: usize,
        what: &str,
        expected: AccessorType,
        components: &[ComponentType],
        allow_normalized: bool,
    ) -> Result<Vec<f64>> {
        let root = self.root;
        let Some(accessor) = root.accessors.get(index) else {
            return Err(self.error(format!(
                "{what} refers to accessor {index}, which does not exist (the file has {} \
                 accessors)",
                root.accessors.len()
            )));
        };
        let label = format!("accessor {index} ({what})");
        let Checked::Valid(ty) = accessor.type_ else {
            return Err(self.error(format!("{label} has an invalid type")));
        };
        if ty != expected {
            return Err(self.error(format!(
                "{label} has type {}, expected {}",
                type_name(ty),
                type_name(expected)
            )));
        }
        let component = match accessor.component_type {
            Checked::Valid(c) if components.contains(&c.0) => c.0,
            Checked::Valid(c) => {
                return Err(self.error(format!(
                    "{label} has component type {}, which is not allowed here",
                    component_name(c.0)
                )))
            }
            Checked::Invalid => {
                return Err(self.error(format!("{label} has an invalid component type")))
            }
        };
        let layout = Layout {
            offset: accessor.byte_offset.map_or(0, |o| o.0),
            count: accessor.count.0,
            component,
            multiplicity: ty.multiplicity(),
            normalized: allow_normalized && accessor.normalized,
            strided: true,
        };
        let mut values = match accessor.buffer_view {
            Some(view) => self.read_elements(view.value(), layout, &label)?,
            None => {
                if layout.count > MAX_UNBACKED_ELEMENTS {
                    return Err(self.error(format!(
                        "{label} declares {} elements without a buffer view; at most \
                         {MAX_UNBACKED_ELEMENTS} are supported",
                        layout.count
                    )));
                }
                vec![0.0; layout.count as usize * layout.multiplicity]
            }
        };
        if let Some(sparse) = &accessor.sparse {
            let count = sparse.count.0;
            if count > layout.count {
                return Err(self.error(format!(
                    "{label}: its sparse count {count} exceeds its count {}",
                    layout.count
                )));
            }
            let index_component = match sparse.indices.component_type {
                Checked::Valid(c) => c.0,
                Checked::Invalid => {
                    return Err(self.error(format!(
                        "{label}: its sparse indices have an invalid component type"
                    )))
                }
            };
            let indices = self.read_elements(
                sparse.indices.buffer_view.value(),
                Layout {
                    offset: sparse.indices.byte_offset.0,
                    count,
                    component: index_component,
                    multiplicity: 1,
                    normalized: false,
                    strided: false,
                },
                &format!("{label} sparse indices"),
            )?;
            let replacements = self.read_elements(
                sparse.values.buffer_view.value(),
                Layout {
                    offset: sparse.values.byte_offset.0,
                    count,
                    strided: false,
                    ..layout
                },
                &format!("{label} sparse values"),
            )?;
            let m = layout.multiplicity;
            for (i, &target) in indices.iter().enumerate() {
                let target = target as usize;
                let slot = target
                    .checked_mul(m)
                    .and_then(|start| values.get_mut(start..start.checked_add(m)?));
                let new = replacements.get(i * m..(i + 1) * m);
                match (slot, new) {
                    (Some(slot), Some(new)) => slot.copy_from_slice(new),
                    _ => {
                        return Err(self.error(format!(
                            "{label}: sparse index {target} is out of range (count {})",
                            layout.count
                        )))
                    }
                }
            }
        }
        Ok(values)
    }

    /// Reads `layout.count` elements from a buffer view, every range checked first.
    pub(super) fn read_elements(
        &mut self,
        view_index: usize,
        layout: Layout,
        what: &str,
    ) -> Result<Vec<f64>> {
        let file = self.file;
        let size = component_size(layout.component);
        let element = size * layout.multiplicity;
        let (data, view_stride) = self.view(view_index, what)?;
        let stride = match view_stride {
            Some(s) if layout.strided => s,
            _ => element,
        };
        if stride < element {
            return Err(parse_error(
                file,
                format!(
                    "{what}: buffer view {view_index} has byteStride {stride}, less than the \
                     {element}-byte element"
                ),
            ));
        }
        if layout.count == 0 {
            return Ok(Vec::new());
        }
        let needed = (layout.count - 1)
            .checked_mul(stride as u64)
            .and_then(|n| n.checked_add(element as u64))
            .and_then(|n| n.checked_add(layout.offset));
        if needed.is_none_or(|n| n > data.len() as u64) {
            return Err(parse_error(
                file,
                format!(
                    "{what}: {} elements of {element} bytes (stride {stride}) at offset {} do \
                     not fit in buffer view {view_index} ({} bytes)",
                    layout.count,
                    layout.offset,
                    data.len()
                ),
            ));
        }
        let count = layout.count as usize;
        let mut values = Vec::with_capacity(count * layout.multiplicity);
        for i in 0..count {
            let at = layout.offset as usize + i * stride;
            for c in 0..layout.multiplicity {
                let Some(v) = component(data, at + c * size, layout.component, layout.normalized)
                else {
                    return Err(parse_error(file, format!("{what}: data out of range")));
                };
                values.push(v);
            }
        }
        Ok(values)
    }
}

pub(super) fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// One component at byte `at` of `data`, little-endian.
pub(super) fn component(data: &[u8], at: usize, c: ComponentType, normalized: bool) -> Option<f64> {
    fn bytes<const N: usize>(data: &[u8], at: usize) -> Option<[u8; N]> {
        data.get(at..at.checked_add(N)?)?.try_into().ok()
    }
    Some(match c {
        ComponentType::I8 => {
            let v = f64::from(i8::from_le_bytes(bytes(data, at)?));
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(u8::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes(bytes(data, at)?));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => {
            let v = f64::from(u32::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 4_294_967_295.0
            } else {
                v
            }
        }
        ComponentType::F32 => f64::from(f32::from_le_bytes(bytes(data, at)?)),
    })
}

pub(super) fn type_name(t: AccessorType) -> &'static str {
    match t {
        AccessorType::Scalar => "SCALAR",
        AccessorType::Vec2 => "VEC2",
        AccessorType::Vec3 => "VEC3",
        AccessorType::Vec4 => "VEC4",
        AccessorType::Mat2 => "MAT2",
        AccessorType::Mat3 => "MAT3",
        AccessorType::Mat4 => "MAT4",
    }
}

pub(super) fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}
