# firmware/: what runs on the sync controller boards. The protocol (one header, shared with the
# host link), the ATmega32U4 firmware (cross-compiled with Debian's gcc-avr + avr-libc) and the
# Linux USB-gadget controller program (gadget/: FunctionFS + GPIO lines through libgpiod).
add_library(fringe_sync_protocol INTERFACE)
add_library(fringe::sync_protocol ALIAS fringe_sync_protocol)
target_include_directories(fringe_sync_protocol INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)

# The gadget controller: a program of its own, it runs on the controller board, not beside fringe.
if(FRINGE_HAVE_GPIOD)
  add_executable(fringe-sync-gadget gadget/fringe_sync_gadget.cpp)
  target_link_libraries(fringe-sync-gadget PRIVATE fringe::sync_protocol PkgConfig::GPIOD
    Threads::Threads fringe::build_settings)
endif()

option(FRINGE_FIRMWARE "Build the ATmega32U4 sync controller firmware (needs gcc-avr, avr-libc)" ON)
if(NOT FRINGE_FIRMWARE)
  return()
endif()
find_program(FRINGE_AVR_GCC avr-gcc)
find_program(FRINGE_AVR_OBJCOPY avr-objcopy)
find_program(FRINGE_AVR_SIZE avr-size)
if(NOT FRINGE_AVR_GCC OR NOT FRINGE_AVR_OBJCOPY OR NOT FRINGE_AVR_SIZE)
  message(STATUS "avr-gcc not found: the ATmega32U4 firmware and its simavr tests left out "
                 "(scripts/setup installs gcc-avr, binutils-avr and avr-libc)")
  return()
endif()

set(firmware_sources ${CMAKE_CURRENT_SOURCE_DIR}/avr/sync_controller.c)
set(firmware_headers ${CMAKE_CURRENT_SOURCE_DIR}/include/fringe/sync_protocol.h)
set(firmware_outputs)
# Two clock variants: 16 MHz (5 V Leonardo / Pro Micro) and 8 MHz (3.3 V Pro Micro).
foreach(mhz 16 8)
  set(elf ${CMAKE_CURRENT_BINARY_DIR}/fringe-sync-atmega32u4-${mhz}mhz.elf)
  set(hex ${CMAKE_CURRENT_BINARY_DIR}/fringe-sync-atmega32u4-${mhz}mhz.hex)
  add_custom_command(OUTPUT ${elf}
    COMMAND ${FRINGE_AVR_GCC} -mmcu=atmega32u4 -DF_CPU=${mhz}000000 -Os -std=gnu99 -g
            -Wall -Wextra -Werror -ffunction-sections -fdata-sections -Wl,--gc-sections
            -I${CMAKE_CURRENT_SOURCE_DIR}/include -o ${elf} ${firmware_sources}
    COMMAND ${FRINGE_AVR_SIZE} --mcu=atmega32u4 ${elf}
    DEPENDS ${firmware_sources} ${firmware_headers}
    COMMENT "firmware: atmega32u4 at ${mhz} MHz"
    VERBATIM)
  add_custom_command(OUTPUT ${hex}
    COMMAND ${FRINGE_AVR_OBJCOPY} -O ihex -R .eeprom ${elf} ${hex}
    DEPENDS ${elf}
    VERBATIM)
  list(APPEND firmware_outputs ${elf} ${hex})
endforeach()
add_custom_target(fringe_firmware ALL DEPENDS ${firmware_outputs})
set(FRINGE_FIRMWARE_ELF ${CMAKE_CURRENT_BINARY_DIR}/fringe-sync-atmega32u4-16mhz.elf
    CACHE INTERNAL "the 16 MHz firmware, run by the simavr tests")
