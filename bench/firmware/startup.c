/* Minimal Cortex-M4F start-up for the firmware measurements: vector table, .data/.bss set-up,
 * FPU on, main(), then a semihosting exit. Semihosting output (SYS_WRITE0) and the SysTick
 * counter are here too; without -DSEMIHOSTING the image has no output at all. */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);

#ifdef SEMIHOSTING
static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
void sh_write(const char *s) { semihost(0x04, s); } /* SYS_WRITE0 */
static void sh_exit(int code) {
    const uint32_t args[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, (uint32_t)code};
    semihost(0x20, args); /* SYS_EXIT_EXTENDED */
    semihost(0x18, (const void *)0x20026u); /* SYS_EXIT */
}
#endif

void Reset_Handler(void) {
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss; dst++) *dst = 0;
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access (FPU) */
    __asm__ volatile("dsb\n isb");
    int rc = main();
#ifdef SEMIHOSTING
    sh_exit(rc);
#else
    (void)rc;
#endif
    for (;;) {
    }
}

static void Default_Handler(void) {
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    &_estack, (void *)Reset_Handler, (void *)Default_Handler, (void *)Default_Handler,
    (void *)Default_Handler, (void *)Default_Handler, (void *)Default_Handler, 0, 0, 0, 0,
    (void *)Default_Handler, (void *)Default_Handler, 0, (void *)Default_Handler,
    (void *)Default_Handler,
};
