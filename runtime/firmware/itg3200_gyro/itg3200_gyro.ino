// Arduino Nano + ITG-3200: print the z-axis rate as ASCII lines over USB serial.
//
// Line protocol (must match runtime/protocols/gyro_line.py byte for byte):
//
//   $GZ,<seq>,<t_us>,<raw_z>,<raw_temp>*<CC>\r\n
//
//   seq       uint16 sample counter, wraps
//   t_us      micros() when the sample was read, uint32, wraps
//   raw_z     GYRO_ZOUT (0x21:0x22), int16, 14.375 LSB per deg/s
//   raw_temp  TEMP_OUT  (0x1B:0x1C), int16, degC = 35 + (raw + 13200) / 280
//   CC        XOR of the bytes between '$' and '*', two upper-case hex digits
//
// Opening the USB port toggles DTR, which resets the Nano: the bootloader waits ~1.5 s, then
// setup() prints the banner below.  Wiring: SDA = A4, SCL = A5, AD0 low (address 0x68),
// VDD/VIO = 3.3 V.

#include <Wire.h>

#define ITG3200_ADDR   0x68   // AD0 tied low (0x69 when high)
#define REG_WHO_AM_I   0x00
#define REG_SMPLRT_DIV 0x15
#define REG_DLPF_FS    0x16
#define REG_INT_CFG    0x17
#define REG_INT_STATUS 0x1A
#define REG_TEMP_OUT_H 0x1B
#define REG_GYRO_XOUT_H 0x1D  // X, Y, Z: 0x1D..0x22, high byte first
#define REG_PWR_MGM    0x3E

#define SERIAL_BAUD    115200
#define RATE_HZ        100
#define FS_SEL_2000    (3 << 3)  // full scale +-2000 deg/s (the only valid FS_SEL)
#define DLPF_42HZ      3         // DLPF_CFG = 3: 42 Hz bandwidth, 1 kHz internal sampling
#define PLL_X_GYRO     1         // PWR_MGM CLK_SEL = 1: PLL with the X gyro reference

static uint16_t seq = 0;

static void writeReg(uint8_t reg, uint8_t value) {
  Wire.beginTransmission(ITG3200_ADDR);
  Wire.write(reg);
  Wire.write(value);
  Wire.endTransmission();
}

static bool readRegs(uint8_t reg, uint8_t *buf, uint8_t n) {
  Wire.beginTransmission(ITG3200_ADDR);
  Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return false;  // repeated start
  if (Wire.requestFrom((uint8_t)ITG3200_ADDR, n) != n) return false;
  for (uint8_t i = 0; i < n; i++) buf[i] = Wire.read();
  return true;
}

static uint8_t xorChecksum(const char *s) {
  uint8_t c = 0;
  while (*s) c ^= (uint8_t)*s++;
  return c;
}

void setup() {
  Serial.begin(SERIAL_BAUD);
  Wire.begin();
  Wire.setClock(400000L);

  writeReg(REG_PWR_MGM, 0x80);          // H_RESET
  delay(5);
  writeReg(REG_PWR_MGM, PLL_X_GYRO);    // better clock than the internal oscillator
  writeReg(REG_SMPLRT_DIV, (1000 / RATE_HZ) - 1);  // 1 kHz / (9 + 1) = 100 Hz
  writeReg(REG_DLPF_FS, FS_SEL_2000 | DLPF_42HZ);
  writeReg(REG_INT_CFG, 0x01);          // RAW_RDY_EN: poll INT_STATUS for fresh data
  delay(60);                            // gyro start-up time (datasheet: 50 ms)

  Serial.print(F("# ITG3200 gyro v1 rate_hz="));
  Serial.print(RATE_HZ);
  Serial.println(F(" lsb_per_dps=14.375 dlpf_hz=42 fs=2000"));
  Serial.println(F("# format $GZ,seq,t_us,raw_z,raw_temp*xor"));
}

void loop() {
  // The ITG-3200's own 100 Hz sample clock paces the output: wait for RAW_DATA_RDY
  // (reading INT_STATUS clears it).
  uint8_t status = 0;
  if (!readRegs(REG_INT_STATUS, &status, 1) || !(status & 0x01)) return;

  uint8_t t[2];
  uint8_t g[6];
  unsigned long t_us = micros();
  if (!readRegs(REG_TEMP_OUT_H, t, 2)) return;
  if (!readRegs(REG_GYRO_XOUT_H, g, 6)) return;   // 0x1D..0x22
  int16_t raw_temp = (int16_t)((t[0] << 8) | t[1]);
  int16_t raw_z = (int16_t)((g[4] << 8) | g[5]); // GYRO_ZOUT_H 0x21, GYRO_ZOUT_L 0x22

  char payload[48];
  snprintf(payload, sizeof(payload), "GZ,%u,%lu,%d,%d", seq, t_us, raw_z, raw_temp);
  char line[56];
  snprintf(line, sizeof(line), "$%s*%02X\r\n", payload, xorChecksum(payload));
  Serial.print(line);
  seq++;
}
