//! H.264 byte streams (ITU-T H.264 Annex B, what OpenH264 writes) to MP4 samples (ISO/IEC
//! 14496-15 §5.3.3: NAL units each preceded by its length, here 4 bytes big-endian).

/// `nal_unit_type` (ITU-T H.264 Table 7-1) of a sequence parameter set.
pub const NAL_SPS: u8 = 7;
/// `nal_unit_type` of a picture parameter set.
pub const NAL_PPS: u8 = 8;

/// The NAL units of an Annex B byte stream without their start codes. The stream is split
/// by [`openh264::nal_units`] at each `00 00 01` (emulation prevention, H.264 §7.4.1, keeps
/// that sequence out of NAL units); the zero bytes before a start code
/// (`trailing_zero_8bits`, or the first byte of a 4-byte start code) belong to no unit.
pub fn nal_units(stream: &[u8]) -> Vec<&[u8]> {
    openh264::nal_units(stream)
        .filter_map(|unit| {
            let unit = unit.strip_prefix(&[0, 0, 1])?;
            let end = unit.iter().rposition(|&b| b != 0)? + 1;
            Some(&unit[..end])
        })
        .collect()
}

/// The `nal_unit_type` of a NAL unit (its first byte's low 5 bits).
pub fn nal_type(unit: &[u8]) -> u8 {
    unit.first().map_or(0, |b| b & 0x1f)
}

/// Appends `unit` to `sample` as a 4-byte big-endian length and the unit.
pub fn push_length_prefixed(sample: &mut Vec<u8>, unit: &[u8]) {
    let length = u32::try_from(unit.len()).expect("a NAL unit of one frame is below 4 GiB");
    sample.extend_from_slice(&length.to_be_bytes());
    sample.extend_from_slice(unit);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_three_and_four_byte_start_codes() {
        // SPS (0x67), PPS (0x68) after 4-byte start codes, an IDR slice (0x65) after a
        // 3-byte one, with a trailing zero byte before it.
        let stream = [
            0, 0, 0, 1, 0x67, 0x42, 0, 0x1f, 0, 0, 0, 1, 0x68, 0xce, 0x3c, 0x80, 0, 0, 0, 1, 0x65,
            0x88, 0x84,
        ];
        let units = nal_units(&stream);
        assert_eq!(
            units,
            vec![
                &[0x67, 0x42, 0, 0x1f][..],
                &[0x68, 0xce, 0x3c, 0x80],
                &[0x65, 0x88, 0x84]
            ]
        );
        assert_eq!(
            units.iter().map(|u| nal_type(u)).collect::<Vec<_>>(),
            vec![NAL_SPS, NAL_PPS, 5]
        );
        assert!(nal_units(&[0, 0, 0]).is_empty());
        assert!(nal_units(&[]).is_empty());
    }

    #[test]
    fn length_prefix_is_big_endian() {
        let mut sample = Vec::new();
        push_length_prefixed(&mut sample, &[0x65, 1, 2]);
        push_length_prefixed(&mut sample, &[0x41]);
        assert_eq!(sample, vec![0, 0, 0, 3, 0x65, 1, 2, 0, 0, 0, 1, 0x41]);
    }
}
